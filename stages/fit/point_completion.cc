#include "stages/fit/point_completion.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"

namespace retarget {
namespace {

// An expression weight of 1 costs as much as one point off by this share of the face's size,
// about a tracker's noise: it settles what the given points do not see (the weights are held
// within the photos, where the points do see them, by bounds rather than by this pull).
constexpr double kWeightPrior = 0.03;
// Given points off the fit by more than this (px) are discounted: a slip of the marking.
constexpr double kLossPx = 2.0;
constexpr int kIterations = 50;
// The given rigid points fix the fit's affine pose when they are conditioned at least this
// share as well as all of them: then the fit's own bases place the rest (exact for the views
// the photos span, where a 3-D shape from two views has only an assumed depth).
constexpr double kDeterminedShare = 0.3;

// One given point against the posed, mixed shape. Parameters: the pose (angle-axis, log
// scale, centre x and y) and the weights of the expressions other than neutral.
struct GivenPoint {
  cv::Point3d base;                  // the neutral shape's point
  std::vector<cv::Point3d> offsets;  // each other expression's shape minus neutral, here
  cv::Point2d target;
  double weight;

  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    const T* pose = blocks[0];
    const T* w = blocks[1];
    T x[3] = {T(base.x), T(base.y), T(base.z)};
    for (size_t e = 0; e < offsets.size(); ++e) {
      x[0] += w[e] * offsets[e].x;
      x[1] += w[e] * offsets[e].y;
      x[2] += w[e] * offsets[e].z;
    }
    T turned[3];
    ceres::AngleAxisRotatePoint(pose, x, turned);
    const T scale = exp(pose[3]);
    r[0] = T(weight) * (scale * turned[0] + pose[4] - T(target.x));
    r[1] = T(weight) * (scale * turned[1] + pose[5] - T(target.y));
    return true;
  }
};

struct WeightPrior {
  int count;
  double unit;  // px per unit weight
  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    for (int e = 0; e < count; ++e) r[e] = T(unit) * blocks[0][e];
    return true;
  }
};

// The RMS distance of a shape's points from their mean, in x and y: its size.
double Size(const std::vector<cv::Point3d>& shape) {
  cv::Point2d mean(0, 0);
  for (const auto& p : shape) mean += cv::Point2d(p.x, p.y);
  mean *= 1.0 / double(std::max<size_t>(1, shape.size()));
  double sum = 0;
  for (const auto& p : shape)
    sum += (cv::Point2d(p.x, p.y) - mean).dot(cv::Point2d(p.x, p.y) - mean);
  return std::sqrt(sum / double(std::max<size_t>(1, shape.size())));
}

}  // namespace

PointCompletion::PointCompletion(const Rig& rig, const RigModel& model)
    : shapes_(model.shapes), neutral_(NeutralExpression(rig)), point_weights_(PointWeights(rig)) {
  if (!shapes_.empty()) face_size_ = Size(shapes_[neutral_]);
  if (static_cast<int>(model.bases.size()) > neutral_) basis_ = model.bases[neutral_].vectors();
  rigid_ = rig.rigid_points;
  rigid_conditioning_ = Conditioning(rigid_);
}

double PointCompletion::Conditioning(const std::vector<int>& points) const {
  if (basis_.empty() || points.size() < 4) return 0;
  cv::Mat rows(static_cast<int>(points.size()), 4, CV_64F);
  for (int i = 0; i < rows.rows; ++i) {
    for (int j = 0; j < 3; ++j) rows.at<double>(i, j) = basis_.at<double>(points[i], j);
    rows.at<double>(i, 3) = 1.0 / std::sqrt(double(basis_.rows));  // a unit vector's share
  }
  cv::Mat w;
  cv::SVD::compute(rows, w, cv::SVD::NO_UV);
  return w.at<double>(0) > 0 ? w.at<double>(3) / w.at<double>(0) : 0;
}

bool PointCompletion::PoseDetermined(const Points& given) const {
  std::vector<int> known;
  for (int k : rigid_)
    if (IsKnown(given[k])) known.push_back(k);
  const double c = Conditioning(known);
  return c >= kDeterminedShare * rigid_conditioning_;
}

CompletedPoints PointCompletion::Complete(const Points& given, const PointTrust& trust) const {
  CompletedPoints out;
  out.points = given;
  out.trust = trust;
  const size_t n = given.size();
  if (shapes_.empty() || shapes_[neutral_].size() != n) return out;
  const std::vector<cv::Point3d>& rest = shapes_[neutral_];
  std::vector<int> known;
  for (size_t k = 0; k < n; ++k)
    if (IsKnown(given[k]) && point_weights_[k] * trust.Of(k) > 0) known.push_back(int(k));
  out.ok = known.size() == n || PoseDetermined(given);  // nothing to predict
  if (out.ok || known.size() < 4) return out;

  // A start: the neutral shape's camera on the given points.
  std::vector<cv::Point3d> world;
  Points seen;
  std::vector<double> weights;
  for (int k : known)
    world.push_back(rest[k]), seen.push_back(given[k]),
        weights.push_back(point_weights_[k] * trust.Of(k));
  OrthoCamera start;
  try {
    start = FitOrthoCamera(world, seen, weights);
  } catch (const RunError&) {
    return out;
  }
  if (!std::isfinite(start.scale) || start.scale <= 0) return out;
  double pose[6];
  const double* rotation = start.rotation.val;
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(rotation), pose);
  pose[3] = std::log(start.scale), pose[4] = start.centre.x, pose[5] = start.centre.y;

  std::vector<int> others;
  for (int e = 0; e < static_cast<int>(shapes_.size()); ++e)
    if (e != neutral_) others.push_back(e);
  const int m = static_cast<int>(others.size());
  std::vector<double> w(std::max(1, m), 0.0);

  ceres::Problem problem;
  for (int k : known) {
    auto* point = new GivenPoint{rest[k], {}, given[k], point_weights_[k] * trust.Of(k)};
    for (int e : others) point->offsets.push_back(shapes_[e][k] - rest[k]);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<GivenPoint>(point);
    cost->AddParameterBlock(6);
    cost->AddParameterBlock(static_cast<int>(w.size()));
    cost->SetNumResiduals(2);
    problem.AddResidualBlock(cost, new ceres::HuberLoss(kLossPx), pose, w.data());
  }
  if (m > 0) {
    auto* prior = new ceres::DynamicAutoDiffCostFunction<WeightPrior>(
        new WeightPrior{m, kWeightPrior * start.scale * face_size_});
    prior->AddParameterBlock(m);
    prior->SetNumResiduals(m);
    problem.AddResidualBlock(prior, nullptr, w.data());
    // Within the photos: a face the rig shows. Beyond them (a weight below 0 presses the lips
    // thinner than neutral) is the fit's to find from the given points.
    for (int j = 0; j < m; ++j) {
      problem.SetParameterLowerBound(w.data(), j, 0.0);
      problem.SetParameterUpperBound(w.data(), j, 1.0);
    }
  } else {
    problem.SetParameterBlockConstant(w.data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = kIterations;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (double v : pose)
    if (!std::isfinite(v)) return out;
  if (!summary.IsSolutionUsable()) return out;

  ceres::AngleAxisToRotationMatrix(pose, ceres::RowMajorAdapter3x3(out.camera.rotation.val));
  out.camera.scale = std::exp(pose[3]);
  out.camera.centre = {pose[4], pose[5]};
  out.weights.assign(shapes_.size(), 0.0);
  double sum = 0;
  for (int j = 0; j < m; ++j) out.weights[others[j]] = w[j], sum += w[j];
  out.weights[neutral_] = 1.0 - sum;
  if (out.trust.confidence.size() != n) out.trust.confidence.assign(n, 1.0f);
  for (size_t k = 0; k < n; ++k) {
    if (IsKnown(given[k])) continue;
    cv::Point3d x = rest[k];
    for (int j = 0; j < m; ++j) x += w[j] * (shapes_[others[j]][k] - rest[k]);
    out.points[k] = out.camera.Project(x);
    out.trust.confidence[k] = static_cast<float>(kPredictedTrust * trust.Of(k));
    ++out.predicted;
  }
  out.ok = true;
  return out;
}

}  // namespace retarget
