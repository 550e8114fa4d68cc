// The linear combination of views of one expression (paper section 3.1, eqs. 8-11).
//
// Under orthographic projection every view's centred x and y coordinate vectors lie in the
// 3-D row space of the centred 3-D shape, so the first three principal vectors p1..p3 of
// the photos' centred coordinate vectors span every view:
//   x = ax1 p1 + ax2 p2 + ax3 p3 + tx,   y = ay1 p1 + ay2 p2 + ay3 p3 + ty.
// Translation is a coefficient of its own (the paper assumes none). The principal vectors
// come from an SVD of the coordinate vectors (not mean-subtracted across views, which would
// lose a dimension of the span).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <vector>

#include "stages/rig/pts_io.h"

namespace retarget {

// PoseBasis::conditioning() below which photos are one pose (the third basis vector is
// noise).
inline constexpr double kMinPoseConditioning = 0.01;

// The coefficients of one view in a basis.
struct PoseCoefficients {
  std::array<double, 3> ax{}, ay{};
  double tx = 0, ty = 0;
};

// The angle in degrees between the directions two views look along, in the basis's own
// coordinates (the normals of the planes their x and y coefficient rows span). The basis is
// an affine image of the 3-D shape, so this is not the head's angle, but it is 0 for the
// same view and grows as the views part: what two photos fix without knowing the angles.
double ViewAngleDeg(const PoseCoefficients& a, const PoseCoefficients& b);

class PoseBasis {
 public:
  PoseBasis() = default;
  // From two or more photos of one expression, each with the same N >= 4 points, all known.
  explicit PoseBasis(const std::vector<Points>& photos);

  int points() const { return vectors_.rows; }
  // N x 3, column i = p_(i+1) (unit length, orthogonal).
  const cv::Mat& vectors() const { return vectors_; }
  // Singular values of all the centred coordinate vectors, largest first. The fourth and
  // later ones measure what three vectors cannot explain (non-rigidity, perspective, noise);
  // singular_values()[2] / [0] small means the poses are too alike for a stable basis.
  const std::vector<double>& singular_values() const { return singular_values_; }
  double conditioning() const;  // singular_values()[2] / singular_values()[0]

  // Least squares from the known points of `target` (NaN = unknown), each weighted by
  // `weights` (empty: all 1). Needs 4 known points with non-zero weight that are not
  // coplanar in the basis; RunError otherwise.
  PoseCoefficients Fit(const Points& target, const std::vector<double>& weights = {}) const;
  // All N points of the view with these coefficients.
  Points Synthesize(const PoseCoefficients& c) const;
  // The coefficients of photo i of the photos the basis was built from (exact fit).
  PoseCoefficients PhotoCoefficients(size_t i) const { return photo_coefficients_.at(i); }

 private:
  cv::Mat vectors_;  // N x 3, CV_64F
  std::vector<double> singular_values_;
  std::vector<PoseCoefficients> photo_coefficients_;
};

}  // namespace retarget
