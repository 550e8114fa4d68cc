// The --expression-track keyframe file, for a rig of three expressions in three regions.
#include "fuzz/fuzz_util.h"
#include "stages/fit/expression_track.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const std::string path = fuzz::WriteInput(data, size, "expressions.yaml");
  return fuzz::Expect([&] {
    const ExpressionTrack track(path, {"neutral", "smile", "open"}, {"mouth", "eyes", "brows"});
    for (const int64_t frame : {int64_t(-1), int64_t(0), int64_t(7), int64_t(1) << 40})
      for (const auto& region : track.At(frame)) {
        double sum = 0;
        for (const double w : region) {
          if (!std::isfinite(w)) std::abort();
          sum += w;
        }
        if (std::abs(sum - 1.0) > 1e-6) std::abort();  // each region's weights sum to 1
      }
  });
}
