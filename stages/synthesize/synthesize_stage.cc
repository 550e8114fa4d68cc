#include "stages/synthesize/synthesize_stage.h"

#include <fmt/format.h>

#include "base/text.h"

namespace retarget {

const OptionTable<SynthesizeOptions>& TableOf(const SynthesizeOptions&) {
  static const auto table =
      OptionTable<SynthesizeOptions>("synthesize")
          .Int("max_sources", &SynthesizeOptions::max_sources, 1, 16,
               "rig photos blended into each face (a photo fades in and out of them)")
          .Bool("cull_backfaces", &SynthesizeOptions::cull_backfaces,
                "leave out triangles turned away from the camera")
          .Real("pose_floor_deg", &SynthesizeOptions::pose_floor_deg, 0.1, 90.0,
                "pose weights are 1 / (angle^power + floor^power)")
          .Real("pose_power", &SynthesizeOptions::pose_power, 0.5, 8.0,
                "how fast a photo's weight falls with its angle to the target (paper: 2)")
          .Choice("gaze", &SynthesizeOptions::gaze,
                  {{"follow", GazeMode::kFollow}, {"keep", GazeMode::kKeep}},
                  "the subject's irises look where the performer's do (follow), or as in the "
                  "rig's photos (keep)");
  return table;
}

void SynthesizeStage::process(Frame& frame, StageContext&) {
  const FitResult& fit = frame.Get<FitResult>();
  const Orientation& orientation = frame.Get<Orientation>();
  if (!fit.ok || !orientation.ok || frame.status == FrameStatus::kPassthrough) {
    frame.Put(SynthesizedFace{});
    return;
  }
  const TrackResult* track = frame.Find<TrackResult>();
  SynthesizedFace face =
      synthesizer_.Render({fit.points, fit.point_weights, fit.rest_points,
                           track && track->found ? track->points : Points{}, fit.gaze_shift},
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
