#include "stages/synthesize/blend_weights.h"

#include <algorithm>
#include <cmath>

#include "stages/face/head_pose.h"

namespace retarget {

std::vector<BlendSource> BlendWeights(const std::vector<cv::Matx33d>& photo_rotations,
                                      const std::vector<int>& photo_expressions,
                                      const cv::Matx33d& target_rotation,
                                      const std::vector<double>& expression_weights,
                                      const BlendOptions& options) {
  const size_t n = photo_rotations.size();
  std::vector<double> pose(n);
  std::vector<double> per_expression(expression_weights.size(), 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double angle = AngleBetween(photo_rotations[i], target_rotation);
    pose[i] = 1.0 / (std::pow(angle, options.power) + std::pow(options.floor_deg, options.power));
    per_expression[photo_expressions[i]] += pose[i];
  }
  std::vector<BlendSource> sources;
  for (size_t i = 0; i < n; ++i) {
    const int e = photo_expressions[i];
    const double b = std::max(0.0, expression_weights[e]);
    if (b > 0 && per_expression[e] > 0)
      sources.push_back({static_cast<int>(i), b * pose[i] / per_expression[e]});
  }
  std::sort(sources.begin(), sources.end(),
            [](const BlendSource& a, const BlendSource& b) { return a.weight > b.weight; });
  if (static_cast<int>(sources.size()) > options.max_sources) sources.resize(options.max_sources);
  double total = 0;
  for (const auto& s : sources) total += s.weight;
  if (total <= 0) {  // every expression weight <= 0: the nearest photo alone
    size_t best = 0;
    for (size_t i = 1; i < n; ++i) best = pose[i] > pose[best] ? i : best;
    return {{static_cast<int>(best), 1.0}};
  }
  for (auto& s : sources) s.weight /= total;
  return sources;
}

}  // namespace retarget
