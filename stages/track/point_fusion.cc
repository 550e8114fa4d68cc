#include "stages/track/point_fusion.h"

#include <vector>

#include "base/statistics.h"

namespace retarget {

namespace {

// Fewer rigid points than this known in a reading leave its common motion unknown.
constexpr int kLeastRigid = 6;

// `reading` with each rigid point that it moved from `previous` away from the rigid points'
// common (median) motion by more than `reach` px carried by that common motion instead;
// `strayed` marks them. Unchanged when too few rigid points are known to tell.
Points CarryStrayRigid(const Points& previous, const Points& reading, double reach,
                       std::vector<bool>* strayed) {
  strayed->assign(reading.size(), false);
  if (previous.size() != 68 || reading.size() != 68) return reading;
  auto known = [&](int k) { return IsKnown(previous[k]) && IsKnown(reading[k]); };
  std::vector<double> dx, dy;
  for (int k : kIbug68InnerRigidPoints)
    if (known(k))
      dx.push_back(reading[k].x - previous[k].x), dy.push_back(reading[k].y - previous[k].y);
  if (int(dx.size()) < kLeastRigid) return reading;
  const cv::Point2d common(Median(dx), Median(dy));
  Points carried = reading;
  for (int k : kIbug68InnerRigidPoints)
    if (known(k) && cv::norm(reading[k] - previous[k] - common) > reach) {
      carried[k] = previous[k] + common;
      (*strayed)[k] = true;
    }
  return carried;
}

}  // namespace

Points FusePoints(const Points& previous, const Points& predicted, const Points& flowed,
                  double size, const FusionOptions& options) {
  if (flowed.size() != predicted.size()) return predicted;
  const double reach = options.agree_frac * size;
  std::vector<bool> flow_strayed, predictor_strayed;
  const Points flow = CarryStrayRigid(previous, flowed, reach, &flow_strayed);
  const Points prediction = CarryStrayRigid(previous, predicted, reach, &predictor_strayed);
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
