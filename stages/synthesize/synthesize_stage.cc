#include "stages/synthesize/synthesize_stage.h"

namespace retarget {

void SynthesizeStage::process(Frame& frame, StageContext&) {
  const FitResult& fit = frame.Get<FitResult>();
  const Orientation& orientation = frame.Get<Orientation>();
  if (!fit.ok || !orientation.ok || frame.status == FrameStatus::kPassthrough) {
    frame.Put(SynthesizedFace{});
    return;
  }
  const TrackResult* track = frame.Find<TrackResult>();
  frame.Put(synthesizer_.Render({fit.points, fit.point_weights, fit.rest_points,
                                 track && track->found ? track->points : Points{}},
                                frame.image.size(), orientation));
}

}  // namespace retarget
