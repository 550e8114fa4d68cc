// The fit stage: FrameFitter per frame, the lost-face policy, expression tracks.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>

#include "face/iris.h"
#include "pipeline/options.h"
#include "pipeline/stage.h"
#include "stages/fit/expression_track.h"
#include "stages/fit/frame_fitter.h"
#include "stages/fit/gaze_follower.h"
#include "stages/fit/online_rest.h"

namespace retarget {

// The configuration's section for FitOptions (config/default.yaml).
const OptionTable<FitOptions>& TableOf(const FitOptions&);

class FitStage : public FrameStage {
 public:
  // `neutral`: the performer's rest (relative mode), estimated from the whole clip before
  // the run or taken from a named frame; or, with `online`, found as the frames come; empty
  // and no `online`: the first frame fitted.
  FitStage(const Rig& rig, const RigModel& model, FitOptions options, LostPolicy on_lost,
           PerformerNeutral neutral, std::unique_ptr<ExpressionTrack> expressions,
           std::unique_ptr<OnlineRest> online = nullptr);
  std::string_view name() const override { return "fit"; }
  bool light() const override { return true; }
  bool reads_whole_image() const override { return false; }
  Contract contract() const override { return {{SlotOf<TrackResult>()}, {SlotOf<FitResult>()}}; }
  void open(const StreamInfo& stream, StageContext& ctx) override;
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;

 private:
  // The fit's rest and what is measured against it (the eyes' openness at rest).
  void UseRest(const PerformerNeutral& neutral);

  FitOptions options_;
  LostPolicy on_lost_;
  PerformerNeutral neutral_;
  std::unique_ptr<ExpressionTrack> expressions_;
  std::unique_ptr<OnlineRest> online_;
  FrameFitter fitter_;
  GazeFollower gaze_;
  // The performer's eyes' openness at rest (NaN: unknown), and how surely their irises show
  // while open: a track without irises (a track file without them), or eyes behind glare,
  // say nothing of shut eyes by an iris's absence.
  std::array<double, 2> rest_openness_{NAN, NAN};
  IrisReliability iris_reliability_;
  FitResult last_;
  int64_t held_ = 0, fell_back_ = 0, extrapolated_ = 0, not_fitted_ = 0, fitted_ = 0;
  std::map<std::string, int64_t> cut_;  // frames per CutMotion phrase
};

// What the performer's rest was taken from, for the log: "412 frames (mouth at rest as in
// frame 123, eyes 40, brows 7)" or "frame 12 (--neutral-frame)".
std::string DescribeNeutral(const PerformerNeutral& neutral, const FaceLayout& layout);

}  // namespace retarget
