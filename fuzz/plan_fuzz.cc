// The segment plan reader (retarget --plan, join): a plan.json as a user's engine hands it
// back, edited, truncated or not a plan at all.
#include "app/segments.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const std::string path = fuzz::WriteInput(data, size, "plan.json");
  return fuzz::Expect([&] {
    const SegmentPlan plan = ReadPlan(path);
    // A plan read back is whole: its segments name their own frames.
    for (const PlanSegment& s : plan.segments)
      if (s.end < s.begin) std::abort();
  });
}
