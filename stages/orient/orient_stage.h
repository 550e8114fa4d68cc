// The orient stage: each frame's head orientation from the rig's 3-D rigid shape aligned to
// the frame's synthesized points (no second pass, no clip buffer), for the blending
// weights, culling and depth order, and the report's angles; counts the frames turned
// further than the rig's photos.
#pragma once

#include "pipeline/stage.h"
#include "stages/orient/head_orientation.h"

namespace retarget {

class OrientStage : public FrameStage {
 public:
  OrientStage(const Rig& rig, const RigModel& model);
  std::string_view name() const override { return "orient"; }
  bool light() const override { return true; }
  bool reads_whole_image() const override { return false; }
  Contract contract() const override { return {{SlotOf<FitResult>()}, {SlotOf<Orientation>()}}; }
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;

 private:
  const Rig& rig_;
  const RigModel& model_;
  double rig_yaw_min_ = 1e9, rig_yaw_max_ = -1e9;  // what the rig's photos span
  double margin_deg_ = 0;                          // how far past that span a turn is still covered
  double yaw_min_ = 1e9, yaw_max_ = -1e9;          // what the video reaches
  int64_t beyond_ = 0;
};

}  // namespace retarget
