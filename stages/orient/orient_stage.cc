#include "stages/orient/orient_stage.h"

#include <fmt/format.h>

#include <algorithm>

namespace retarget {

namespace {
// Beyond the rig's span by more: extrapolating. Photos in one pose only (one portrait, or
// all frontal) turn by the mean face's depth, which holds to about 30 degrees before the
// turn shows skin the photos never saw.
constexpr double kCoverageMarginDeg = 10.0, kOnePoseMarginDeg = 30.0;
constexpr double kOnePoseSpanDeg = 10.0;  // photos' yaw spanning less: one pose
}  // namespace

OrientStage::OrientStage(const Rig& rig, const RigModel& model) : rig_(rig), model_(model) {
  for (const auto& a : model.angles) {
    rig_yaw_min_ = std::min(rig_yaw_min_, a.yaw_deg);
    rig_yaw_max_ = std::max(rig_yaw_max_, a.yaw_deg);
  }
  margin_deg_ =
      rig_yaw_max_ - rig_yaw_min_ < kOnePoseSpanDeg ? kOnePoseMarginDeg : kCoverageMarginDeg;
}

void OrientStage::process(Frame& frame, StageContext&) {
  const FitResult& fit = frame.Get<FitResult>();
  Orientation& o =
      frame.Put(fit.ok ? OrientHead(rig_, model_, fit.points, fit.weights) : Orientation{});
  if (!o.ok || frame.status != FrameStatus::kOk) return;
  if (!HasHeadAngles(model_.orientation_source)) return;  // no span in degrees to compare
  yaw_min_ = std::min(yaw_min_, o.angles.yaw_deg), yaw_max_ = std::max(yaw_max_, o.angles.yaw_deg);
  o.beyond_rig = o.angles.yaw_deg < rig_yaw_min_ - margin_deg_ ||
                 o.angles.yaw_deg > rig_yaw_max_ + margin_deg_;
  beyond_ += o.beyond_rig;
}

StageSummary OrientStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"frames beyond the rig's poses", beyond_}};
  if (beyond_ > 0) {
    const double lo = rig_yaw_min_, hi = rig_yaw_max_;
    const double need = yaw_max_ > hi + margin_deg_ ? yaw_max_ : yaw_min_;
    s.warnings.push_back(fmt::format(
        "{} frames turn further than the rig's photos (yaw {:.0f} to {:.0f}; the video reaches "
        "{:.0f} to {:.0f}): add a photo at yaw {:+.0f}",
        beyond_, lo, hi, yaw_min_, yaw_max_, need));
  }
  return s;
}

}  // namespace retarget
