// The OpenFace 2.0 CSV reader of --track-file, frame by frame as the job reads it.
#include "fuzz/fuzz_util.h"
#include "stages/track/track_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const std::string path = fuzz::WriteInput(data, size, "openface.csv");
  return fuzz::Expect([&] {
    const auto reader = OpenTrack(path);
    for (int64_t frame = 0; frame < 64; ++frame) reader->ForFrame(frame);
  });
}
