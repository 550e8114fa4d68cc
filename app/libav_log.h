// FFmpeg's av_log messages routed into the "libav" spdlog logger, with FFmpeg's levels
// mapped to ours (its warnings are shown at -v only: decoders warn per damaged macroblock,
// and what matters is counted and summarised by the stages).
#pragma once

namespace retarget {
void BridgeLibavLog();
}
