// The video demux and decode path: VideoReader on the input as a file, every frame read
// (up to a bound), as the job's decode stage reads it.
#include "fuzz/fuzz_util.h"
#include "media/video_reader.h"

extern "C" {
#include <libavutil/log.h>
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  av_log_set_level(AV_LOG_QUIET);  // damaged input makes FFmpeg talk; the checks are ours
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const std::string path = fuzz::WriteInput(data, size, "video");
  return fuzz::Expect([&] {
    VideoReaderOptions options;
    options.threads = 1;           // deterministic: one input, one path through the decoder
    options.max_megapixels = 1.0;  // small pictures only: the fuzzer's time goes to parsing
    VideoReader reader(path, options);
    DecodedFrame frame;
    for (int i = 0; i < 50 && reader.Read(&frame); ++i) {
      if (frame.bgr.cols != reader.info().width || frame.bgr.rows != reader.info().height)
        std::abort();  // every frame comes at the stream's size
    }
    reader.CheckErrorRate();
  });
}
