// Texture blending weights (paper section 4.1): photos in a similar pose and expression
// weigh more. A photo's pose weight is 1 / (angle^2 + floor^2), the angle being between its
// view and the target's (between their orientations, or where angles are not known, between
// their views in the pose basis's own coefficients); each expression's share of the total is its
// mixing weight b_j (negative weights give no texture), split among its photos by pose weight. The
// `max_sources` heaviest photos are kept, each less the weight of the first one left out (so a
// photo joins and leaves them at no weight, never switched), and renormalised.
#pragma once

#include <opencv2/core.hpp>

#include <utility>
#include <vector>

#include "face/face_results.h"

namespace retarget {

struct BlendOptions {
  int max_sources = 4;
  double floor_deg = 2.0;  // keeps an exact pose match from dividing by zero
  double power = 2.0;      // the paper's inverse square
};

// Weights that differ per point (expression by region): each photo's weight at each point,
// for the `max_sources` photos that weigh most over the face; the sources' weights are those
// totals, normalised.
struct PointBlend {
  std::vector<BlendSource> sources;
  std::vector<std::vector<float>> point_weights;  // [source][point]
};
// `photo_angles_deg`: per photo, the angle between its view and the target's.
PointBlend BlendPointWeights(const std::vector<double>& photo_angles_deg,
                             const std::vector<int>& photo_expressions,
                             const std::vector<std::vector<double>>& point_mix,
                             const BlendOptions& options);

// The angle between each photo's orientation and the target's, in degrees.
std::vector<double> AnglesTo(const std::vector<cv::Matx33d>& photo_rotations,
                             const cv::Matx33d& target_rotation);

// One mix for the whole face, by orientation.
std::vector<BlendSource> BlendWeights(const std::vector<cv::Matx33d>& photo_rotations,
                                      const std::vector<int>& photo_expressions,
                                      const cv::Matx33d& target_rotation,
                                      const std::vector<double>& expression_weights,
                                      const BlendOptions& options);

}  // namespace retarget
