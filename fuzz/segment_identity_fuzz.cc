// What join reads back from a segment's container: the container itself (ProbeVideoPart,
// its tag, packets and timestamps) and the identity its tag holds, checked against a plan.
// The input is the container's bytes; the same bytes are also checked as a tag's text.
#include "app/segments.h"
#include "fuzz/fuzz_util.h"
#include "media/video_concat.h"

extern "C" {
#include <libavutil/log.h>
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  av_log_set_level(AV_LOG_QUIET);  // damaged input makes FFmpeg talk; the checks are ours
  return 0;
}

namespace {

// The plan the seeds' tags were made for (fuzz/corpus/segment_identity/).
retarget::SegmentPlan SeedPlan() {
  retarget::SegmentPlan plan;
  plan.id = "plan-id";
  plan.input_fingerprint = "input-fingerprint";
  plan.rig_fingerprint = "rig-fingerprint";
  plan.segments.push_back({0, 0, 10, "segment.mkv", 0, 9});
  return plan;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  static const SegmentPlan plan = SeedPlan();
  const std::string path = fuzz::WriteInput(data, size, "segment.mkv");
  fuzz::Expect([&] {
    const VideoPart part = ProbeVideoPart(path, "retarget_segment");
    if (part.packets < 0) std::abort();
    SegmentIdentityProblem(plan, plan.segments[0], part.tag);
  });
  SegmentIdentityProblem(plan, plan.segments[0],
                         std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
