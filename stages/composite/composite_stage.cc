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
  const TrackResult& track = frame.Get<TrackResult>();
  const CompositeResult& drawn =
      frame.Put(CompositeFace(frame.image, face, track.found ? track.points : Points{}, layout_,
                              options_, opacity, &state_));
  frame.changed |= drawn.roi;
}

}  // namespace retarget
