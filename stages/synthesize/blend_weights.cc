#include "stages/synthesize/blend_weights.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "face/head_pose.h"

namespace retarget {

std::vector<double> AnglesTo(const std::vector<cv::Matx33d>& photo_rotations,
                             const cv::Matx33d& target_rotation) {
  std::vector<double> angles;
  for (const auto& r : photo_rotations) angles.push_back(AngleBetween(r, target_rotation));
  return angles;
}

PointBlend BlendPointWeights(const std::vector<double>& photo_angles_deg,
                             const std::vector<int>& photo_expressions,
                             const std::vector<std::vector<double>>& point_mix,
                             const BlendOptions& options) {
  const size_t n = photo_angles_deg.size();
  const size_t n_expr = point_mix.empty() ? 0 : point_mix.front().size();
  // Pose weight of each photo, and its share among its expression's photos.
  std::vector<double> pose(n), per_expression(n_expr, 0.0), share(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double angle = photo_angles_deg[i];
    pose[i] = 1.0 / (std::pow(angle, options.power) + std::pow(options.floor_deg, options.power));
    per_expression[photo_expressions[i]] += pose[i];
  }
  for (size_t i = 0; i < n; ++i) share[i] = pose[i] / per_expression[photo_expressions[i]];
  // Each photo's weight at each point: its expression's weight there (negative weights give
  // no texture), split by pose.
  std::vector<std::vector<float>> weights(n, std::vector<float>(point_mix.size(), 0.f));
  std::vector<double> total(n, 0.0);
  for (size_t i = 0; i < n; ++i)
    for (size_t k = 0; k < point_mix.size(); ++k) {
      const double w = std::max(0.0, point_mix[k][photo_expressions[i]]) * share[i];
      weights[i][k] = static_cast<float>(w);
      total[i] += w;
    }
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return total[a] > total[b]; });
  // The heaviest photos are kept, each less the weight of the first one left out: a photo
  // leaves (or joins) the kept ones at no weight, so its texture fades out instead of
  // switching off as it changes places with another.
  const size_t kept = std::min(n, static_cast<size_t>(std::max(0, options.max_sources)));
  double cut = kept < n ? total[order[kept]] : 0, above = 0, all = 0;
  for (size_t r = 0; r < kept; ++r) above += std::max(0.0, total[order[r]] - cut);
  for (size_t r = 0; r < n; ++r) all += total[r];
  if (above <= 1e-9 * all) cut = 0;  // as heavy as the first left out: the kept ones as they are
  PointBlend out;
  double sum = 0;
  for (size_t r = 0; r < kept; ++r) {
    const size_t i = order[r];
    const double weight = total[i] - cut;
    if (weight <= 0) break;
    const float scale = static_cast<float>(weight / total[i]);
    for (float& w : weights[i]) w *= scale;
    out.sources.push_back({static_cast<int>(i), weight});
    out.point_weights.push_back(std::move(weights[i]));
    sum += weight;
  }
  if (out.sources.empty()) {  // every expression weight <= 0: the nearest photo alone
    const size_t best = std::max_element(pose.begin(), pose.end()) - pose.begin();
    out.sources = {{static_cast<int>(best), 1.0}};
    out.point_weights = {std::vector<float>(point_mix.size(), 1.f)};
    return out;
  }
  for (auto& s : out.sources) s.weight /= sum;
  return out;
}

std::vector<BlendSource> BlendWeights(const std::vector<cv::Matx33d>& photo_rotations,
                                      const std::vector<int>& photo_expressions,
                                      const cv::Matx33d& target_rotation,
                                      const std::vector<double>& expression_weights,
                                      const BlendOptions& options) {
  return BlendPointWeights(AnglesTo(photo_rotations, target_rotation), photo_expressions,
                           {expression_weights}, options)
      .sources;
}

}  // namespace retarget
