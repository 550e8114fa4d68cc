// The .pts reader (300-W point files: rigs, --track-dir), both origins.
#include "fuzz/fuzz_util.h"
#include "stages/rig/pts_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const int origin : {0, 1})
    retarget::fuzz::Expect([&] {
      const retarget::Points points = retarget::ParsePts(text, "fuzz.pts", origin);
      // What was read writes and reads back.
      const retarget::Points again =
          retarget::ParsePts(retarget::FormatPts(points, origin), "again.pts", origin);
      if (again.size() != points.size()) std::abort();
    });
  return 0;
}
