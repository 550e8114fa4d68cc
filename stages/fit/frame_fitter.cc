#include "stages/fit/frame_fitter.h"

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "stages/rig/factorization.h"
#include "stages/rig/triangulation.h"

namespace retarget {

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

// Frame-to-frame motion of the face's points (as a share of its size) that a steady
// tracker's noise reaches; faster motion eases the pose smoothing.
constexpr double kPoseNoise = 0.1;
// The same for a region's expression, in the subject's eye distances: still lids and brows
// change by well under this from frame to frame, a blink's by 0.05-0.1.
constexpr double kExpressionNoise = 0.03;

// The x, y of a 3-D shape: its canonical view.
Points Flat(const std::vector<cv::Point3d>& shape) {
  Points out;
  for (const auto& p : shape) out.emplace_back(p.x, p.y);
  return out;
}

std::vector<Points> FlatShapes(const RigModel& model) {
  std::vector<Points> out;
  for (const auto& shape : model.shapes) out.push_back(Flat(shape));
  return out;
}

// The triangles inside an opening that closes (an eye between its lids, the mouth between
// its inner lips): shut, they have no area, which is a closing, not a fold (and they are
// drawn beneath the lids and lips).
std::vector<Triangle> WithoutOpenings(const std::vector<Triangle>& mesh, const FaceLayout& l) {
  std::vector<Triangle> out;
  for (const auto& t : mesh)
    if (!InOpening(t, l)) out.push_back(t);
  return out;
}

// Motion beyond the rig is eased off as it nears a fold (a triangle turned over): all of it
// while a fold would take this many times as much, less toward a fold in proportion, and at
// the fold 1/kFoldMargin of it. Halving it at the fold and not before, as was done, made the
// face jump back between two frames as a mouth opened past one (d18 frame 121: the drawn
// opening fell from 49 px to 29 while the performer's grew); holding it right at the fold
// kept too much of a motion that folds (d18's mouth-width correlation 0.81 -> 0.49), a margin
// of 2 too little (its opening's amplitude 0.59 -> 0.44).
constexpr double kFoldMargin = 1.5;

}  // namespace

FrameFitter::FrameFitter(const Rig& rig, const RigModel& model, FitOptions options)
    : rig_(rig),
      model_(model),
      options_(options),
      neutral_(NeutralExpression(rig)),
      point_weights_(PointWeights(rig, options.jaw_weight)),
      transfer_(LayoutOf(rig), Flat(model.shapes[NeutralExpression(rig)]), FlatShapes(model),
                NeutralExpression(rig), point_weights_,
                {options.max_extrapolation, options.motion_gain}) {
  foldable_ = WithoutOpenings(rig.triangles, LayoutOf(rig));
  if (!rig.photos.empty() && !rig.triangles.empty()) {
    const double c = MeshCoverage(rig.photos[0].points, rig.triangles);
    mesh_sign_ = c > 0 ? 1 : c < 0 ? -1 : 0;
  }
  // Self-reenactment: the performer is the subject, at rest in its own neutral.
  performer_shape_ = model.shapes[neutral_];
  if (options.mode == FitMode::kAbsolute)
    transfer_.SetPerformerNeutral(Flat(model.shapes[neutral_]), false);
}

CanonicalShape FrameFitter::Canonical(const Points& tracked, const PointTrust& trust) const {
  return Canonicalize(tracked, performer_shape_, rig_.rigid_points, trust);
}

std::vector<cv::Point3d> FrameFitter::DepthAt(const std::vector<std::vector<double>>& mix) const {
  std::vector<cv::Point3d> shape = performer_shape_;
  const auto& rest = model_.shapes[neutral_];
  for (size_t k = 0; k < shape.size(); ++k)
    for (size_t e = 0; e < model_.shapes.size(); ++e)
      shape[k].z += mix[k][e] * (model_.shapes[e][k].z - rest[k].z);
  return shape;
}

void FrameFitter::SetPerformerNeutral(const PerformerNeutral& neutral) {
  if (neutral.empty()) return;
  if (!neutral.shape3d.empty()) performer_shape_ = neutral.shape3d;
  transfer_.SetPerformerNeutral(neutral.shape, options_.mode == FitMode::kRelative);
}

PerformerNeutral PerformerRest(const Rig& rig, const RigModel& model,
                               const std::vector<int64_t>& frames,
                               const std::vector<Points>& images, std::optional<int64_t> named) {
  const auto& prior = model.shapes[NeutralExpression(rig)];
  const FaceLayout layout = LayoutOf(rig);
  if (named) {
    for (size_t i = 0; i < frames.size(); ++i)
      if (frames[i] == *named)
        return NeutralOfFrame(frames[i], images[i], prior, rig.rigid_points, layout);
    return {};
  }
  return EstimatePerformerNeutral(frames, images, prior, rig.rigid_points, layout);
}

OnlineRest OnlineRestFor(const Rig& rig, const RigModel& model) {
  return OnlineRest(model.shapes[NeutralExpression(rig)], rig.rigid_points, LayoutOf(rig));
}

bool FrameFitter::FitPosesRobustly(const Points& tracked, const PointTrust& trust,
                                   std::vector<PoseCoefficients>* poses, double* residual) {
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
                new PointResidual(basis.vectors().ptr<double>(k), tracked[k], trust.Of(k))),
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

FitResult FrameFitter::Fit(const Points& tracked, const PointTrust& trust) {
  return Solve(tracked, trust, nullptr);
}

FitResult FrameFitter::FitWithWeights(const Points& tracked,
                                      const std::vector<std::vector<double>>& region_weights,
                                      const PointTrust& trust) {
  std::vector<std::vector<double>> per_region = region_weights;
  per_region.resize(transfer_.layout().regions.size(), region_weights.front());
  const TransferResult imposed = transfer_.Imposed(per_region);
  return Solve(tracked, trust, &imposed);
}

FitResult FrameFitter::Solve(const Points& tracked, const PointTrust& trust,
                             const TransferResult* imposed) {
  Solution solution;
  double residual = 0;
  CanonicalShape canonical;
  if (static_cast<int>(tracked.size()) == rig_.n_points &&
      FitPosesRobustly(tracked, trust, &solution.poses, &residual))
    canonical = Canonical(tracked, trust);
  if (!canonical.ok) {
    FitResult fallback = last_good_.result;
    fallback.fell_back = true;
    return fallback;
  }
  if (imposed) {
    solution.expression = *imposed;
  } else {
    if (!transfer_.has_neutral())
      SetPerformerNeutral(
          NeutralOfFrame(0, tracked, performer_shape_, rig_.rigid_points, transfer_.layout()));
    solution.expression = transfer_.Transfer(canonical.shape, trust);
    // Expressions move points in depth too (a smile's corners go back): the pose is taken
    // out again with each point's depth at the expression found, and the fit repeated.
    const CanonicalShape refined =
        Canonicalize(tracked, DepthAt(transfer_.PointMix(solution.expression.geometry_weights)),
                     rig_.rigid_points, trust);
    if (refined.ok) solution.expression = transfer_.Transfer(refined.shape, trust);
    for (int k : rig_.rigid_points) solution.expression.motion[k] = {0, 0};  // they set the pose
  }
  Smooth(&solution);
  if (imposed) solution.expression = *imposed;  // not smoothed
  solution.result.ok = true;
  solution.result.residual_px = residual;
  Place(&solution);
  last_good_ = solution;
  return solution.result;
}

void FrameFitter::Place(Solution* solution) const {
  FitResult& r = solution->result;
  const int n = rig_.n_points;
  std::vector<Points> views;
  for (size_t e = 0; e < model_.bases.size(); ++e)
    views.push_back(model_.bases[e].Synthesize(solution->poses[e]));
  r.region_weights = solution->expression.region_weights;
  r.cut_motion = CutMotion(transfer_.layout(), solution->expression);
  r.point_weights = transfer_.PointMix(r.region_weights);
  r.weights = transfer_.OverallMix(r.region_weights);
  const auto shape_mix = transfer_.PointMix(solution->expression.geometry_weights);
  r.rest_points.assign(n, cv::Point2d(0, 0));
  for (int k = 0; k < n; ++k)
    for (size_t e = 0; e < views.size(); ++e) r.rest_points[k] += shape_mix[k][e] * views[e][k];
  // The motion, canonical, through the frame's camera: the affine camera of the subject's
  // neutral 3-D shape onto its view at this pose.
  r.points = r.rest_points;
  r.motion_px = 0;
  cv::Matx<double, 2, 4> camera;
  try {
    camera = FitAffineCamera(model_.shapes[neutral_], views[neutral_]);
  } catch (const RunError&) {
    return;
  }
  Points motion(n);
  for (int k = 0; k < n; ++k) {
    const cv::Point2d& m = solution->expression.motion[k];
    motion[k] = {camera(0, 0) * m.x + camera(0, 1) * m.y, camera(1, 0) * m.x + camera(1, 1) * m.y};
  }
  // Motion nearing a fold of the mesh is eased off (kFoldMargin).
  const double share =
      FoldingShare(r.rest_points, motion, foldable_, 0.0, kFoldMargin) / kFoldMargin;
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    r.points[k] += share * motion[k];
    sum += share * share * motion[k].dot(motion[k]);
  }
  r.motion_px = std::sqrt(sum / n);
}

double FrameFitter::PoseChange(const Solution& solution) const {
  const PoseBasis& basis = model_.bases[neutral_];
  const Points now = basis.Synthesize(solution.poses[neutral_]);
  const Points before = basis.Synthesize(last_good_.poses[neutral_]);
  double moved = 0, size = 0;
  cv::Point2d centre(0, 0);
  for (const auto& p : before) centre += p * (1.0 / double(before.size()));
  for (size_t k = 0; k < now.size(); ++k) {
    moved += (now[k] - before[k]).dot(now[k] - before[k]);
    size += (before[k] - centre).dot(before[k] - centre);
  }
  // In units of the noise: a share of the face's size.
  const double noise = kPoseNoise * std::sqrt(size / double(now.size()));
  const double change = std::sqrt(moved / double(now.size())) / std::max(noise, 1e-9);
  return change * change;
}

void FrameFitter::Smooth(Solution* solution) const {
  if (!last_good_.result.ok) return;
  // One-pole smoothing toward the previous frame: the solution of a quadratic pull of
  // weight lambda toward it, applied after the robust fit so that the robust loss cannot
  // mistake real motion for outliers. A step is followed with a delay of about lambda frames.
  // The pull eases as the head moves faster than a tracker's noise (as a one-euro filter
  // does): a still head stays put, a turning one is followed without lag.
  const double kp = 1.0 / (1.0 + options_.pose_smoothing / (1.0 + PoseChange(*solution)));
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
  // Expression the same way, region by region: a region that moves faster than a tracker's
  // noise is followed at once while a still one stays put. The lids and brows, which a blink
  // moves in 2-3 frames (a filter of a frame's delay halves it), more sharply: their pull
  // falls with the fourth power of the speed (a blink's first frame is taken 98% of the
  // way), the mouth's with the square.
  TransferResult& now = solution->expression;
  const TransferResult& before = last_good_.expression;
  const std::vector<double> change = transfer_.RegionChange(now, before);
  const FaceLayout& regions = transfer_.layout();
  std::vector<double> ke(change.size());
  for (size_t r = 0; r < change.size(); ++r) {
    const double speed = change[r] / kExpressionNoise;
    ke[r] = 1.0 / (1.0 + options_.expression_smoothing /
                             (1.0 + std::pow(speed, transfer_.fast_region(r) ? 4 : 2)));
  }
  auto pull = [&ke](std::vector<std::vector<double>>& w,
                    const std::vector<std::vector<double>>& w0) {
    for (size_t r = 0; r < w.size(); ++r)
      for (size_t e = 0; e < w[r].size(); ++e) w[r][e] = w0[r][e] + ke[r] * (w[r][e] - w0[r][e]);
  };
  pull(now.region_weights, before.region_weights);
  pull(now.geometry_weights, before.geometry_weights);
  for (size_t k = 0; k < now.motion.size(); ++k) {
    double kk = 0;
    for (size_t r = 0; r < ke.size(); ++r) kk += regions.membership[k][r] * ke[r];
    now.motion[k] = before.motion[k] + kk * (now.motion[k] - before.motion[k]);
  }
}

}  // namespace retarget
