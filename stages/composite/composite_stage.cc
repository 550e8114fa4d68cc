#include "stages/composite/composite_stage.h"

#include <algorithm>

namespace retarget {

void CompositeStage::process(Frame& frame, StageContext&) {
  const SynthesizedFace& face = frame.Get<SynthesizedFace>();
  if (face.roi.empty() || frame.status == FrameStatus::kPassthrough) {
    since_lost_ = 0;
    frame.Put(CompositeResult{});
    return;
  }
  ++since_lost_;
  const double opacity =
      options_.fade_frames > 0 ? std::min(1.0, double(since_lost_) / options_.fade_frames) : 1.0;
  const CompositeResult& drawn = frame.Put(
      CompositeFace(frame.image, face, frame.Get<FitResult>().points, outline_, options_, opacity));
  frame.changed |= drawn.roi;
}

}  // namespace retarget
