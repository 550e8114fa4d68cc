#include "stages/track/point_fusion.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "base/statistics.h"

namespace retarget {

namespace {

// Fewer points than this known in a reading leave their common motion unknown.
constexpr int kLeastRigid = 6;

// The median motion of the points `indices` from `previous` in `reading`; NaN when too few of
// them are known to tell.
cv::Point2d MedianMotion(const Points& previous, const Points& reading,
                         std::span<const int> indices) {
  std::vector<double> dx, dy;
  if (previous.size() == 68 && reading.size() == 68)
    for (int k : indices)
      if (IsKnown(previous[k]) && IsKnown(reading[k]))
        dx.push_back(reading[k].x - previous[k].x), dy.push_back(reading[k].y - previous[k].y);
  if (int(dx.size()) < kLeastRigid) return {NAN, NAN};
  return {Median(dx), Median(dy)};
}

// The rigid points' common motion.
cv::Point2d CommonMotion(const Points& previous, const Points& reading) {
  return MedianMotion(previous, reading, kIbug68InnerRigidPoints);
}

// `reading` with each rigid point that it moved from `previous` away from the rigid points'
// `common` motion by more than `reach` px carried by that common motion instead; `strayed`
// marks them. Unchanged when the common motion is unknown.
Points CarryStrayRigid(const Points& previous, const Points& reading, cv::Point2d common,
                       double reach, std::vector<bool>* strayed) {
  strayed->assign(reading.size(), false);
  if (!IsKnown(common)) return reading;
  Points carried = reading;
  for (int k : kIbug68InnerRigidPoints)
    if (IsKnown(previous[k]) && IsKnown(reading[k]) &&
        cv::norm(reading[k] - previous[k] - common) > reach) {
      carried[k] = previous[k] + common;
      (*strayed)[k] = true;
    }
  return carried;
}

// Whether the predictor misread the mouth: its upper lip moved against the head, past
// `reach`, where the flow's did not. The upper lip hangs from the skull and moves little
// between two frames (speech moves the lower lip, with the jaw); a predictor that reads it
// jumping, while the flow follows it with the head, has taken another edge for the lips (a
// closed, pale mouth's chin fold: d19's track dropped the whole mouth 16 px there).
bool MouthMisread(const Points& previous, const Points& predicted, cv::Point2d predicted_common,
                  const Points& flowed, cv::Point2d flowed_common, double reach) {
  if (!IsKnown(predicted_common) || !IsKnown(flowed_common)) return false;
  std::vector<double> apart;
  for (int k : kIbug68UpperLip)
    if (IsKnown(previous[k]) && IsKnown(predicted[k]) && IsKnown(flowed[k]))
      apart.push_back(cv::norm((predicted[k] - predicted_common) - (flowed[k] - flowed_common)));
  return apart.size() * 2 > std::size(kIbug68UpperLip) && Median(apart) > reach;
}

// An iris moving along its eye by this share of the eye's width in a frame, against the
// brows, is in a saccade: from the first, all the way from the second. A fixation's tremor
// and the locator's own wander stay under the first (the generated head turning to 70
// degrees: 95% of frames under 0.05); d0's saccades move 0.1-0.2.
constexpr double kSaccadeFrom = 0.04, kSaccadeAt = 0.1;
// A head moving this fast (its common motion over the eye's width, a frame) blurs the brows'
// and the irises' readings as much as a saccade moves them (d12: the brows' flow lost 10 of a
// 12 px move): no saccade is told from it, from the first, at all from the second.
constexpr double kBlurringFrom = 0.1, kBlurringAt = 0.3;

// Each eye's corners carried by the head's `common` motion instead of their own flow, by
// `carry` of the way in as far as that eye's iris moves along it against the brows in a
// saccade. The eyes move together: an iris the locator missed in one frame (a saccade's
// blur) moved as the other.
void CarryEyeCornersInSaccade(const Points& previous, const Points& flowed, cv::Point2d common,
                              const IrisMotion& irises, double carry, Points* flow) {
  if (!IsKnown(common) || carry <= 0) return;
  // The brows sit at the eyes' depth, so a turning head moves them as it moves the eyes, and
  // no eye's motion drags them (the nose, ahead of the eyes, moves further in a turn; the
  // corners' own flow is what the iris drags).
  const cv::Point2d brows = MedianMotion(previous, flowed, kIbug68Brows);
  if (!IsKnown(brows)) return;
  for (int e = 0; e < 2; ++e) {
    const auto [outer, inner] = kIbug68EyeCorners[e];
    const cv::Point2d line = previous[inner] - previous[outer];
    const cv::Point2d moved = IsKnown(irises[e]) ? irises[e] : irises[1 - e];
    const double width = cv::norm(line);
    if (!IsKnown(line) || !IsKnown(moved) || width < 1) continue;
    const double along = std::abs((moved - brows).dot(line)) / (width * width);
    const double speed = cv::norm(common) / width;
    const double share = carry * Ramp(along, kSaccadeFrom, kSaccadeAt) *
                         (1 - Ramp(speed, kBlurringFrom, kBlurringAt));
    for (int k : {outer, inner}) (*flow)[k] += share * (previous[k] + common - (*flow)[k]);
  }
}

}  // namespace

Points FusePoints(const Points& previous, const Points& predicted, const Points& flowed,
                  double size, const FusionOptions& options, const IrisMotion& irises) {
  if (flowed.size() != predicted.size()) return predicted;
  const double reach = options.agree_frac * size;
  const cv::Point2d flow_common = CommonMotion(previous, flowed),
                    predicted_common = CommonMotion(previous, predicted);
  std::vector<bool> flow_strayed, predictor_strayed;
  Points flow = CarryStrayRigid(previous, flowed, flow_common, reach, &flow_strayed);
  CarryEyeCornersInSaccade(previous, flowed, flow_common, irises, options.corner_carry, &flow);
  const Points prediction =
      CarryStrayRigid(previous, predicted, predicted_common, reach, &predictor_strayed);
  // A misread mouth is the predictor's stray reading, point by point.
  if (MouthMisread(previous, predicted, predicted_common, flowed, flow_common, reach))
    for (int k = kIbug68Mouth[0]; k <= kIbug68Mouth[1]; ++k) predictor_strayed[k] = true;
  Points fused = prediction;
  for (size_t k = 0; k < fused.size(); ++k) {
    if (!IsKnown(flow[k])) continue;
    // A prediction that strayed only pulls as where the two agree.
    const cv::Point2d d = (predictor_strayed[k] ? predicted[k] : prediction[k]) - flow[k];
    const bool agree = cv::norm(d) < reach || predictor_strayed[k];
    fused[k] = flow[k] + (agree ? options.pull : options.apart_pull) * d;
  }
  return fused;
}

}  // namespace retarget
