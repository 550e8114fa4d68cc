#include "stages/synthesize/synthesize_stage.h"

#include <fmt/format.h>

#include "pipeline/text.h"

namespace retarget {

void SynthesizeStage::process(Frame& frame, StageContext&) {
  const FitResult& fit = frame.Get<FitResult>();
  const Orientation& orientation = frame.Get<Orientation>();
  if (!fit.ok || !orientation.ok || frame.status == FrameStatus::kPassthrough) {
    frame.Put(SynthesizedFace{});
    return;
  }
  const TrackResult* track = frame.Find<TrackResult>();
  SynthesizedFace face = synthesizer_.Render({fit.points, fit.point_weights, fit.rest_points,
                                              track && track->found ? track->points : Points{}},
                                             frame.image.size(), orientation);
  // A face outside the picture shows nothing, rightly; one turned away is a failure. (A held
  // face is shared, not copied: the composite stage only reads it.)
  const std::string nothing = face.roi.empty() ? "" : NothingDrawn(face);
  if (nothing.empty()) {
    have_last_ = true;
    last_ = face;
  } else {
    ++held_;
    held_reason_ = nothing;
    face = last_;
    frame.status = have_last_ ? FrameStatus::kHeld : FrameStatus::kPassthrough;
  }
  frame.Put(std::move(face));
}

StageSummary SynthesizeStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"held", held_}};
  if (held_ > 0)
    s.warnings.push_back(fmt::format("{} showed almost nothing ({}): the last good face was held",
                                     CountOf(held_, "frame"), held_reason_));
  return s;
}

}  // namespace retarget
