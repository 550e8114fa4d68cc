// Which frames of a stream a run writes: all, or [begin, end) by frame (as the decoder
// delivers them, the report's numbering) or by time (the report's time_s, pts x time base),
// with a warm-up stretch before `begin` that goes through the stages but is not written, so
// that what the stages carry from frame to frame (smoothing, held faces, fades) is at
// `begin` what a run over the whole stream has there.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "base/stream_info.h"

namespace retarget {

struct FrameRange {
  enum class Unit { kFrames, kSeconds };
  Unit unit = Unit::kFrames;
  double begin = 0;                                      // first frame (or second) written
  double end = std::numeric_limits<double>::infinity();  // first one not written
  int64_t warm_up_frames = 0;                            // before begin, through the stages
  // A key frame at or before the warm-up (a plan's first pass found it), where the source may
  // start instead of the stream's first frame; frame 0 means the start.
  struct KeyFrame {
    int64_t frame = 0;
    int64_t pts = 0;
  } start;

  bool whole() const { return begin <= 0 && end == std::numeric_limits<double>::infinity(); }
  // Where a frame of `index` and `pts` lies.
  enum class Place { kBefore, kWarmUp, kInside, kAfter };
  Place PlaceOf(int64_t index, int64_t pts, const StreamInfo& stream) const;
  // "0:750", "12.5s:30s", "750:" (to the end).
  std::string ToString() const;
};

// Parses "A:B" (frames, A < B), "A:" (A to the end), or "Xs:Ys" (seconds); ConfigError
// naming `option` otherwise.
FrameRange ParseFrameRange(const std::string& text, const std::string& option = "--range");

}  // namespace retarget
