#include "stages/rig/pose_basis.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"

namespace retarget {

double ViewAngleDeg(const PoseCoefficients& a, const PoseCoefficients& b) {
  const auto normal = [](const PoseCoefficients& c) {
    const cv::Vec3d n =
        cv::Vec3d(c.ax[0], c.ax[1], c.ax[2]).cross(cv::Vec3d(c.ay[0], c.ay[1], c.ay[2]));
    const double len = cv::norm(n);
    return len > 0 ? n / len : n;
  };
  const double cosine = normal(a).dot(normal(b));
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI;
}

PoseBasis::PoseBasis(const std::vector<Points>& photos) {
  if (photos.size() < 2) throw RunError("a pose basis needs two or more photos");
  const int n = static_cast<int>(photos[0].size());
  if (n < 4) throw RunError("a pose basis needs four or more points");
  cv::Mat a(n, static_cast<int>(2 * photos.size()), CV_64F);
  for (size_t f = 0; f < photos.size(); ++f) {
    if (static_cast<int>(photos[f].size()) != n)
      throw RunError("the photos of a pose basis have different numbers of points");
    cv::Point2d mean(0, 0);
    for (const auto& p : photos[f]) {
      if (!IsKnown(p)) throw RunError("a pose basis needs every point of every photo");
      mean += p;
    }
    mean *= 1.0 / n;
    for (int k = 0; k < n; ++k) {
      a.at<double>(k, static_cast<int>(2 * f)) = photos[f][k].x - mean.x;
      a.at<double>(k, static_cast<int>(2 * f + 1)) = photos[f][k].y - mean.y;
    }
  }
  cv::SVD svd(a, cv::SVD::MODIFY_A);
  const int rank = std::min(3, svd.u.cols);
  vectors_ = cv::Mat::zeros(n, 3, CV_64F);
  svd.u.colRange(0, rank).copyTo(vectors_.colRange(0, rank));
  for (int i = 0; i < svd.w.rows; ++i) singular_values_.push_back(svd.w.at<double>(i));
  while (singular_values_.size() < 3) singular_values_.push_back(0.0);
  for (const auto& photo : photos) photo_coefficients_.push_back(Fit(photo));
}

double PoseBasis::conditioning() const {
  return singular_values_.empty() || singular_values_[0] <= 0
             ? 0.0
             : singular_values_[2] / singular_values_[0];
}

PoseCoefficients PoseBasis::Fit(const Points& target, const std::vector<double>& weights) const {
  const int n = points();
  if (static_cast<int>(target.size()) != n)
    throw RunError(fmt::format("{} points given where the rig has {}", target.size(), n));
  std::vector<int> rows;
  for (int k = 0; k < n; ++k)
    if (IsKnown(target[k]) && (weights.empty() || weights[k] > 0)) rows.push_back(k);
  if (rows.size() < 4)
    throw RunError(fmt::format("{} known points; fitting a pose needs at least 4", rows.size()));
  const int m = static_cast<int>(rows.size());
  cv::Mat design(m, 4, CV_64F), rhs(m, 2, CV_64F);
  for (int r = 0; r < m; ++r) {
    const int k = rows[r];
    const double w = weights.empty() ? 1.0 : std::sqrt(weights[k]);
    for (int i = 0; i < 3; ++i) design.at<double>(r, i) = w * vectors_.at<double>(k, i);
    design.at<double>(r, 3) = w;
    rhs.at<double>(r, 0) = w * target[k].x;
    rhs.at<double>(r, 1) = w * target[k].y;
  }
  cv::SVD svd(design);
  const double* s = svd.w.ptr<double>();
  if (s[3] <= 1e-9 * s[0])
    throw RunError("the known points do not determine a pose (too few, or all in a plane)");
  cv::Mat solution;
  svd.backSubst(rhs, solution);
  PoseCoefficients c;
  for (int i = 0; i < 3; ++i) {
    c.ax[i] = solution.at<double>(i, 0);
    c.ay[i] = solution.at<double>(i, 1);
  }
  c.tx = solution.at<double>(3, 0);
  c.ty = solution.at<double>(3, 1);
  return c;
}

Points PoseBasis::Synthesize(const PoseCoefficients& c) const {
  Points out(points());
  for (int k = 0; k < points(); ++k) {
    const double* p = vectors_.ptr<double>(k);
    out[k].x = c.ax[0] * p[0] + c.ax[1] * p[1] + c.ax[2] * p[2] + c.tx;
    out[k].y = c.ay[0] * p[0] + c.ay[1] * p[1] + c.ay[2] * p[2] + c.ty;
  }
  return out;
}

}  // namespace retarget
