#include "stages/fit/frame_fitter.h"

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

#include "stages/rig/factorization.h"
#include "stages/rig/triangulation.h"

namespace retarget {

const OptionTable<FitOptions>& FitOptions::Table() {
  static const auto table =
      OptionTable<FitOptions>("fit")
          .Choice("mode", &FitOptions::mode,
                  {{"relative", FitMode::kRelative}, {"absolute", FitMode::kAbsolute}},
                  "expression as motion from the performer's neutral frame (performer is not the "
                  "subject), or the points themselves (self-reenactment)")
          .Choice("loss", &FitOptions::loss,
                  {{"huber", RobustLoss::kHuber},
                   {"cauchy", RobustLoss::kCauchy},
                   {"none", RobustLoss::kNone}},
                  "robust loss against tracker outliers")
          .Real("loss_px", &FitOptions::loss_px, 0.1, 100.0,
                "distance where the robust loss starts to discount a point")
          .Real("pose_smoothing", &FitOptions::pose_smoothing, 0.0, 100.0,
                "pull of the pose toward the previous frame's; delays motion by about this "
                "many frames")
          .Real("expression_smoothing", &FitOptions::expression_smoothing, 0.0, 100.0,
                "pull of the expression weights toward the previous frame's; delays by about "
                "this many frames")
          .Real("max_extrapolation", &FitOptions::max_extrapolation, 0.0, 1.0,
                "expression weights may go this far beyond [0, 1]")
          .Real("jaw_weight", &FitOptions::jaw_weight, 0.0, 1.0,
                "weight of the jaw-line points (they slide along the silhouette) in the "
                "expression fit")
          .Int("max_iterations", &FitOptions::max_iterations, 1, 1000,
               "solver iterations per frame");
  return table;
}

namespace {

// One tracked point against one expression's basis: (P_k a + t) - p, for x and y.
struct PointResidual {
  PointResidual(const double* basis_row, cv::Point2d point, double weight)
      : p{basis_row[0], basis_row[1], basis_row[2]}, target(point), w(weight) {}
  template <class T>
  bool operator()(const T* const c, T* r) const {  // c: ax[3], ay[3], tx, ty
    r[0] = T(w) * (c[0] * p[0] + c[1] * p[1] + c[2] * p[2] + c[6] - T(target.x));
    r[1] = T(w) * (c[3] * p[0] + c[4] * p[1] + c[5] * p[2] + c[7] - T(target.y));
    return true;
  }
  double p[3];
  cv::Point2d target;
  double w;
};

// The expression fit: sum_j b_j D_j - d over a point (D_j: displacement of expression j,
// d: the target displacement), with weights for j != neutral as parameters.
struct ExpressionResidual {
  ExpressionResidual(std::vector<cv::Point2d> basis, cv::Point2d displacement, double weight)
      : d(std::move(basis)), target(displacement), w(weight) {}
  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    const T* b = blocks[0];
    T x(0), y(0);
    for (size_t j = 0; j < d.size(); ++j) x += b[j] * d[j].x, y += b[j] * d[j].y;
    r[0] = T(w) * (x - T(target.x));
    r[1] = T(w) * (y - T(target.y));
    return true;
  }
  std::vector<cv::Point2d> d;
  cv::Point2d target;
  double w;
};

// The neutral expression's weight 1 - sum(b) must stay >= -max_extrapolation.
struct SumResidual {
  SumResidual(int count, double extrapolation) : n(count), limit(extrapolation) {}
  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    const T* b = blocks[0];
    T sum(0);
    for (int j = 0; j < n; ++j) sum += b[j];
    const T excess = sum - T(1.0 + limit);
    r[0] = excess > T(0) ? T(100) * excess : T(0);
    return true;
  }
  int n;
  double limit;
};

ceres::LossFunction* MakeLoss(const FitOptions& o) {
  switch (o.loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(o.loss_px);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(o.loss_px);
    case RobustLoss::kNone:
      return nullptr;
  }
  return nullptr;
}

ceres::Solver::Options SolverOptions(int iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = iterations;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.num_threads = 1;
  return o;
}

bool Finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

double* Params(PoseCoefficients& c, std::array<double, 8>& storage) {
  storage = {c.ax[0], c.ax[1], c.ax[2], c.ay[0], c.ay[1], c.ay[2], c.tx, c.ty};
  return storage.data();
}

PoseCoefficients FromParams(const std::array<double, 8>& s) {
  PoseCoefficients c;
  c.ax = {s[0], s[1], s[2]};
  c.ay = {s[3], s[4], s[5]};
  c.tx = s[6], c.ty = s[7];
  return c;
}

// Faces cover about half of their points' bounding box with their mesh, turned heads
// still a third; below this share a shape is taken for a damaged track.
constexpr double kMinMeshCoverage = 0.1;

}  // namespace

FrameFitter::FrameFitter(const Rig& rig, const RigModel& model, FitOptions options)
    : rig_(rig), model_(model), options_(options) {
  const auto it = std::find(rig.expressions.begin(), rig.expressions.end(), "neutral");
  neutral_ = it == rig.expressions.end() ? 0 : static_cast<int>(it - rig.expressions.begin());
  if (!rig.photos.empty() && !rig.triangles.empty()) {
    const double c = MeshCoverage(rig.photos[0].points, rig.triangles);
    mesh_sign_ = c > 0 ? 1 : c < 0 ? -1 : 0;
  }
  point_weights_ = PointWeights(rig, options.jaw_weight);
}

bool FrameFitter::FitPoses(const Points& tracked, std::vector<PoseCoefficients>* poses,
                           double* residual) {
  int known = 0;
  for (int k : rig_.rigid_points) known += IsKnown(tracked[k]);
  if (known < 4) return false;
  // A shape no face makes, mirrored or collapsed onto a line or a point, is not fitted: the
  // affine camera would follow it, reflection included. Checked when enough is known.
  if (mesh_sign_ != 0) {
    int triangles = 0;
    const double coverage = MeshCoverage(tracked, rig_.triangles, &triangles) * mesh_sign_;
    if (4 * triangles >= static_cast<int>(rig_.triangles.size()) && coverage < kMinMeshCoverage)
      return false;
  }
  const size_t n_expr = model_.bases.size();
  poses->resize(n_expr);
  double sum = 0;
  int count = 0;
  for (size_t e = 0; e < n_expr; ++e) {
    const PoseBasis& basis = model_.bases[e];
    // Warm start: the previous solution, or a plain least-squares fit.
    PoseCoefficients start;
    Points rigid_only(tracked.size(), cv::Point2d(NAN, NAN));
    for (int k : rig_.rigid_points) rigid_only[k] = tracked[k];
    try {
      start = last_good_.result.ok ? last_good_.poses[e] : basis.Fit(rigid_only);
    } catch (const std::exception&) {
      return false;
    }
    std::array<double, 8> x;
    Params(start, x);
    // A robust solve, then one trim: points far off both the loss scale and the others'
    // residuals (a tracker's wild point) are left out and the pose solved again. With ten
    // rigid points and eight unknowns a robust loss alone still lets one wild point pull.
    std::vector<int> use;
    for (int k : rig_.rigid_points)
      if (IsKnown(tracked[k])) use.push_back(k);
    for (int pass = 0; pass < 2; ++pass) {
      ceres::Problem problem;
      for (int k : use)
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<PointResidual, 2, 8>(
                new PointResidual(basis.vectors().ptr<double>(k), tracked[k], 1.0)),
            MakeLoss(options_), x.data());
      ceres::Solver::Summary summary;
      ceres::Solve(SolverOptions(options_.max_iterations), &problem, &summary);
      if (!summary.IsSolutionUsable() || !Finite(x.data(), 8)) return false;
      if (pass == 1 || use.size() <= 5) break;
      const Points view = basis.Synthesize(FromParams(x));
      std::vector<double> r;
      for (int k : use) r.push_back(cv::norm(view[k] - tracked[k]));
      std::vector<double> sorted = r;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double limit = std::max(3.0 * options_.loss_px, 3.0 * sorted[sorted.size() / 2]);
      std::vector<int> kept;
      for (size_t i = 0; i < use.size(); ++i)
        if (r[i] <= limit) kept.push_back(use[i]);
      if (kept.size() == use.size() || kept.size() < 5) break;
      use = kept;
    }
    (*poses)[e] = FromParams(x);
    const Points view = basis.Synthesize((*poses)[e]);
    for (int k : rig_.rigid_points)
      if (IsKnown(tracked[k])) {
        const cv::Point2d d = view[k] - tracked[k];
        sum += d.dot(d), ++count;
      }
  }
  *residual = std::sqrt(sum / std::max(1, count));
  return true;
}

bool FrameFitter::FitWeights(const Points& tracked, const std::vector<PoseCoefficients>& poses,
                             std::vector<double>* weights) {
  const int n_expr = static_cast<int>(model_.bases.size());
  weights->assign(n_expr, 0.0);
  (*weights)[neutral_] = 1.0;
  if (n_expr == 1) return true;
  std::vector<Points> views;
  for (int e = 0; e < n_expr; ++e) views.push_back(model_.bases[e].Synthesize(poses[e]));
  // The target: the points, as a displacement from the subject's neutral view at this pose.
  Points target(rig_.n_points, cv::Point2d(NAN, NAN));
  for (int k = 0; k < rig_.n_points; ++k)
    if (IsKnown(tracked[k])) target[k] = tracked[k] - views[neutral_][k];
  // Unknowns: the weights of the expressions other than neutral.
  std::vector<int> others;
  for (int e = 0; e < n_expr; ++e)
    if (e != neutral_) others.push_back(e);
  const int m = static_cast<int>(others.size());
  std::vector<double> b(m, 0.0);
  if (last_good_.result.ok)
    for (int j = 0; j < m; ++j) b[j] = last_good_.result.weights[others[j]];
  ceres::Problem problem;
  for (int k = 0; k < rig_.n_points; ++k) {
    if (!IsKnown(target[k]) || point_weights_[k] <= 0) continue;
    std::vector<cv::Point2d> d;
    for (int e : others) d.push_back(views[e][k] - views[neutral_][k]);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<ExpressionResidual>(
        new ExpressionResidual(d, target[k], point_weights_[k]));
    cost->AddParameterBlock(m);
    cost->SetNumResiduals(2);
    // Plain least squares: linear in the weights, so the identity bias comes off exactly.
    problem.AddResidualBlock(cost, nullptr, b.data());
  }
  if (problem.NumResidualBlocks() == 0) return false;
  auto* sum = new ceres::DynamicAutoDiffCostFunction<SumResidual>(
      new SumResidual(m, options_.max_extrapolation));
  sum->AddParameterBlock(m);
  sum->SetNumResiduals(1);
  problem.AddResidualBlock(sum, nullptr, b.data());
  // Relative mode fits the raw weights with room for the performer's identity bias, which is
  // taken off afterwards; absolute mode bounds them directly.
  const double room = options_.mode == FitMode::kRelative ? 1.0 : 0.0;
  for (int j = 0; j < m; ++j) {
    problem.SetParameterLowerBound(b.data(), j, -options_.max_extrapolation - room);
    problem.SetParameterUpperBound(b.data(), j, 1.0 + options_.max_extrapolation + room);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options_.max_iterations), &problem, &summary);
  if (!summary.IsSolutionUsable() || !Finite(b.data(), m)) return false;
  double total = 0;
  for (int j = 0; j < m; ++j) (*weights)[others[j]] = b[j], total += b[j];
  (*weights)[neutral_] = 1.0 - total;
  return true;
}

void FrameFitter::RemoveBias(std::vector<double>* weights) const {
  // The performer's face at their neutral frame, seen through the subject's basis, is their
  // identity bias; what is left is their expression, bounded as in absolute mode.
  double total = 0;
  for (size_t e = 0; e < weights->size(); ++e) {
    if (static_cast<int>(e) == neutral_) continue;
    double& w = (*weights)[e];
    w = std::clamp(w - bias_[e], -options_.max_extrapolation, 1.0 + options_.max_extrapolation);
    total += w;
  }
  (*weights)[neutral_] = 1.0 - total;
}

FitResult FrameFitter::Fit(const Points& tracked, bool neutral) {
  FitSolution solution;
  FitResult& result = solution.result;
  double residual = 0;
  if (static_cast<int>(tracked.size()) != rig_.n_points ||
      !FitPoses(tracked, &solution.poses, &residual)) {
    FitResult fallback = last_good_.result;
    fallback.fell_back = true;
    return fallback;
  }
  const bool weights_ok = FitWeights(tracked, solution.poses, &result.weights);
  if (weights_ok && options_.mode == FitMode::kRelative) {
    if (neutral || bias_.empty()) bias_ = result.weights;  // the performer's neutral frame
    RemoveBias(&result.weights);
  }
  if (!weights_ok) {
    if (!last_good_.result.ok) {
      result.weights.assign(model_.bases.size(), 0.0);
      result.weights[neutral_] = 1.0;
    } else {
      result.weights = last_good_.result.weights;
    }
  }
  Smooth(&solution);
  result.ok = true;
  result.residual_px = residual;
  result.points = MixExpressions(model_, solution.poses, result.weights);
  last_good_ = solution;
  return result;
}

void FrameFitter::Smooth(FitSolution* solution) const {
  if (!last_good_.result.ok) return;
  // One-pole smoothing toward the previous frame: the solution of a quadratic pull of
  // weight lambda toward it, applied after the robust fit so that the robust loss cannot
  // mistake real motion for outliers. A step is followed with a delay of about lambda frames.
  const double kp = 1.0 / (1.0 + options_.pose_smoothing);
  for (size_t e = 0; e < solution->poses.size(); ++e) {
    PoseCoefficients& c = solution->poses[e];
    const PoseCoefficients& p = last_good_.poses[e];
    for (int i = 0; i < 3; ++i) {
      c.ax[i] = p.ax[i] + kp * (c.ax[i] - p.ax[i]);
      c.ay[i] = p.ay[i] + kp * (c.ay[i] - p.ay[i]);
    }
    c.tx = p.tx + kp * (c.tx - p.tx);
    c.ty = p.ty + kp * (c.ty - p.ty);
  }
  const double ke = 1.0 / (1.0 + options_.expression_smoothing);
  std::vector<double>& w = solution->result.weights;
  const std::vector<double>& previous = last_good_.result.weights;
  for (size_t e = 0; e < w.size(); ++e) w[e] = previous[e] + ke * (w[e] - previous[e]);
}

FitResult FrameFitter::FitWithWeights(const Points& tracked, const std::vector<double>& weights) {
  FitSolution solution;
  FitResult& result = solution.result;
  double residual = 0;
  if (static_cast<int>(tracked.size()) != rig_.n_points ||
      !FitPoses(tracked, &solution.poses, &residual)) {
    FitResult fallback = last_good_.result;
    fallback.fell_back = true;
    return fallback;
  }
  result.weights = weights;
  Smooth(&solution);
  result.weights = weights;  // imposed weights are not smoothed
  result.ok = true;
  result.residual_px = residual;
  result.points = MixExpressions(model_, solution.poses, result.weights);
  last_good_ = solution;
  return result;
}

}  // namespace retarget
