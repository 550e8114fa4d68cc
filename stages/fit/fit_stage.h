// The fit stage: FrameFitter per frame, the lost-face policy, expression tracks.
#pragma once

#include <memory>
#include <optional>

#include "pipeline/stage.h"
#include "stages/fit/expression_track.h"
#include "stages/fit/frame_fitter.h"

namespace retarget {

class FitStage : public FrameStage {
 public:
  FitStage(const Rig& rig, const RigModel& model, FitOptions options, LostPolicy on_lost,
           std::optional<int64_t> neutral_frame, std::unique_ptr<ExpressionTrack> expressions);
  std::string_view name() const override { return "fit"; }
  Contract contract() const override { return {{SlotOf<TrackResult>()}, {SlotOf<FitResult>()}}; }
  void open(const StreamInfo& stream, StageContext& ctx) override;
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;

 private:
  const Rig& rig_;
  FitOptions options_;
  LostPolicy on_lost_;
  std::optional<int64_t> neutral_frame_;
  std::unique_ptr<ExpressionTrack> expressions_;
  FrameFitter fitter_;
  FitResult last_;
  int64_t held_ = 0, fell_back_ = 0, extrapolated_ = 0;
};

}  // namespace retarget
