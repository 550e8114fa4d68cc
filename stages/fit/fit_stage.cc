#include "stages/fit/fit_stage.h"

#include <fmt/format.h>

#include "pipeline/error.h"

namespace retarget {

FitStage::FitStage(const Rig& rig, const RigModel& model, FitOptions options, LostPolicy on_lost,
                   std::optional<int64_t> neutral_frame,
                   std::unique_ptr<ExpressionTrack> expressions)
    : rig_(rig),
      options_(options),
      on_lost_(on_lost),
      neutral_frame_(neutral_frame),
      expressions_(std::move(expressions)),
      fitter_(rig, model, options) {}

void FitStage::open(const StreamInfo&, StageContext& ctx) {
  ctx.log->info("fit: {} mode, pose delay ~{:.1f} frames, expression delay ~{:.1f} frames{}",
                options_.mode == FitMode::kRelative ? "relative" : "absolute",
                options_.pose_smoothing, options_.expression_smoothing,
                expressions_ ? ", expression from keyframes" : "");
}

void FitStage::process(Frame& frame, StageContext&) {
  const TrackResult& track = frame.Get<TrackResult>();
  if (!track.found) {
    switch (on_lost_) {
      case LostPolicy::kFail:
        throw RunError(fmt::format("no face in frame {} (track.on_lost: fail)", frame.index));
      case LostPolicy::kPassthrough:
        frame.Put(FitResult{});
        frame.status = FrameStatus::kPassthrough;
        return;
      case LostPolicy::kHold:
        frame.Put(last_);
        frame.status = last_.ok ? FrameStatus::kHeld : FrameStatus::kPassthrough;
        held_ += last_.ok;
        return;
    }
  }
  const bool neutral = neutral_frame_ && *neutral_frame_ == frame.index;
  FitResult& r =
      frame.Put(expressions_ ? fitter_.FitWithWeights(track.points, expressions_->At(frame.index))
                             : fitter_.Fit(track.points, neutral));
  r.extrapolating = false;
  for (double w : r.weights) r.extrapolating |= w < -0.02 || w > 1.02;
  fell_back_ += r.fell_back;
  extrapolated_ += r.extrapolating;
  // A frame that could not be fitted shows the last good one: held, as for a lost face.
  frame.status = !r.ok         ? FrameStatus::kPassthrough
                 : r.fell_back ? FrameStatus::kHeld
                               : FrameStatus::kOk;
  if (r.ok && !r.fell_back) last_ = r;
}

StageSummary FitStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"held", held_},
              {"fits fallen back", fell_back_},
              {"expression extrapolated", extrapolated_}};
  if (extrapolated_)
    s.warnings.push_back(
        fmt::format("{} frames needed expression weights beyond the rig's photos "
                    "(a photo of that expression would help)",
                    extrapolated_));
  return s;
}

}  // namespace retarget
