#include "stages/fit/expression_transfer.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "base/error.h"
#include "base/statistics.h"

namespace retarget {
namespace {

// Point motion (in eye distances) that a steady tracker's noise reaches.
constexpr double kMotionNoise = 0.025;
// How open a shut eye reads, a share of its opening at rest (dlib's points on the real clips'
// blinks: 0.3-0.35; d10's closed frames 0.053 of the eyes' distance against 0.16 at rest).
constexpr double kShutReading = 0.3;
// The lids' and brows' dead zone, a share of the mouth's noise (theirs is a sharper zone).
constexpr double kUpperFaceNoise = 0.85;
// Where among a clip's eye openings the lids' rest lies (see RestFrames).
constexpr double kLidRestQuantile = 0.7;

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * double(v.size() - 1) + 0.5))];
}

// The size of a shape without known features: the RMS distance of its points to their mean.
double ShapeSize(const Points& p) {
  cv::Point2d mean(0, 0);
  int n = 0;
  for (const auto& q : p)
    if (IsKnown(q)) mean += q, ++n;
  if (n == 0) return NAN;
  mean *= 1.0 / n;
  double sum = 0;
  for (const auto& q : p)
    if (IsKnown(q)) sum += (q - mean).dot(q - mean);
  return std::sqrt(sum / n);
}

bool AllKnown(const Points& p, const std::vector<int>& idx) {
  for (int i : idx)
    if (!IsKnown(p[i])) return false;
  return true;
}

// Region measures, each in the shape's units; NaN when a point they need is unknown.
double MouthOpening(const Points& p, const FaceLayout& l) {
  return AllKnown(p, {l.lip_centres[0], l.lip_centres[1]})
             ? p[l.lip_centres[1]].y - p[l.lip_centres[0]].y
             : NAN;
}
double MouthWidth(const Points& p, const FaceLayout& l) {
  return AllKnown(p, {l.mouth_corners[0], l.mouth_corners[1]})
             ? cv::norm(p[l.mouth_corners[1]] - p[l.mouth_corners[0]])
             : NAN;
}
// How far the corners sit above the lips' centre (y down: a smile makes it larger).
double CornerLift(const Points& p, const FaceLayout& l) {
  const std::vector<int> idx{l.lip_centres[0], l.lip_centres[1], l.mouth_corners[0],
                             l.mouth_corners[1]};
  if (!AllKnown(p, idx)) return NAN;
  return 0.5 * (p[l.lip_centres[0]].y + p[l.lip_centres[1]].y) -
         0.5 * (p[l.mouth_corners[0]].y + p[l.mouth_corners[1]].y);
}
double EyeOpening(const Points& p, const FaceLayout& l) {
  double sum = 0;
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < 2; ++i) {
      const int up = l.upper_lids[e][i], low = l.lower_lids[e][i];
      if (!IsKnown(p[up]) || !IsKnown(p[low])) return NAN;
      sum += p[low].y - p[up].y;
    }
  return sum / 4;
}
double EyeWidth(const Points& p, const FaceLayout& l) {
  double sum = 0;
  for (int e = 0; e < 2; ++e) {
    const auto [outer, inner] = l.eye_corners[e];
    if (!IsKnown(p[outer]) || !IsKnown(p[inner])) return NAN;
    sum += cv::norm(p[outer] - p[inner]);
  }
  return sum / 2;
}
// The brows' height above the eyes.
double BrowHeight(const Points& p, const FaceLayout& l) {
  std::vector<int> eyes = l.eyes[0];
  eyes.insert(eyes.end(), l.eyes[1].begin(), l.eyes[1].end());
  if (!AllKnown(p, eyes) || !AllKnown(p, l.brows)) return NAN;
  return Centroid(p, eyes).y - Centroid(p, l.brows).y;
}

// The measures that are known (a frame missing a point it needs gives NaN).
std::vector<double> Known(const std::vector<double>& values) {
  std::vector<double> known;
  for (double v : values)
    if (std::isfinite(v)) known.push_back(v);
  return known;
}

// Per frame, how far a measure is from `centre` (its median over the clip when NaN), in
// units of its spread over the clip.
std::vector<double> Deviation(const std::vector<double>& values, double floor_unit,
                              double centre = NAN) {
  const std::vector<double> known = Known(values);
  if (!std::isfinite(centre)) centre = Median(known);
  const double spread = std::max(Quantile(known, 0.95) - Quantile(known, 0.05), floor_unit);
  std::vector<double> out;
  for (double v : values) out.push_back(std::isfinite(v) ? std::abs(v - centre) / spread : 1e9);
  return out;
}

// The frames of lowest activity: the `share` of them, at least a few.
std::vector<size_t> Calmest(const std::vector<double>& activity, double share) {
  std::vector<size_t> order(activity.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return activity[a] < activity[b]; });
  size_t keep = std::max<size_t>(std::min<size_t>(5, order.size()),
                                 static_cast<size_t>(share * double(order.size())));
  keep = std::min(keep, order.size());
  while (keep > 1 && activity[order[keep - 1]] >= 1e9) --keep;  // frames missing the region
  order.resize(keep);
  return order;
}

// A bounded quadratic: min 1/2 w'Hw - g'w with lo <= w <= hi and sum(w) <= sum_max. As a
// least-squares problem for Ceres: with H = L L', |L'w - L^-1 g|^2 is the same up to a
// constant.
struct QuadraticResidual {
  QuadraticResidual(cv::Mat lt, cv::Mat rhs) : lt_(std::move(lt)), rhs_(std::move(rhs)) {}
  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    const T* w = blocks[0];
    for (int i = 0; i < lt_.rows; ++i) {
      T sum = T(-rhs_.at<double>(i));
      for (int j = 0; j < lt_.cols; ++j) sum += T(lt_.at<double>(i, j)) * w[j];
      r[i] = sum;
    }
    return true;
  }
  cv::Mat lt_, rhs_;
};
struct SumLimit {
  SumLimit(int count, double most) : n(count), limit(most) {}
  template <class T>
  bool operator()(T const* const* blocks, T* r) const {
    T sum(0);
    for (int j = 0; j < n; ++j) sum += blocks[0][j];
    const T excess = sum - T(limit);
    r[0] = excess > T(0) ? T(100) * excess : T(0);
    return true;
  }
  int n;
  double limit;
};

std::vector<double> SolveBoundedQuadratic(const cv::Mat& h, const cv::Mat& g, double lo, double hi,
                                          double sum_max) {
  const int m = h.rows;
  // Cholesky of H (positive definite: the ridge is in it).
  cv::Mat l = cv::Mat::zeros(m, m, CV_64F);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = h.at<double>(i, j);
      for (int k = 0; k < j; ++k) s -= l.at<double>(i, k) * l.at<double>(j, k);
      if (i == j)
        l.at<double>(i, i) = std::sqrt(std::max(s, 1e-12));
      else
        l.at<double>(i, j) = s / l.at<double>(j, j);
    }
  cv::Mat y;  // L y = g
  cv::solve(l, g, y, cv::DECOMP_LU);
  std::vector<double> w(m, 0.0);
  ceres::Problem problem;
  auto* cost = new ceres::DynamicAutoDiffCostFunction<QuadraticResidual>(
      new QuadraticResidual(cv::Mat(l.t()), y));
  cost->AddParameterBlock(m);
  cost->SetNumResiduals(m);
  problem.AddResidualBlock(cost, nullptr, w.data());
  auto* sum = new ceres::DynamicAutoDiffCostFunction<SumLimit>(new SumLimit(m, sum_max));
  sum->AddParameterBlock(m);
  sum->SetNumResiduals(1);
  problem.AddResidualBlock(sum, nullptr, w.data());
  for (int j = 0; j < m; ++j) {
    problem.SetParameterLowerBound(w.data(), j, lo);
    problem.SetParameterUpperBound(w.data(), j, hi);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 50;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (double& v : w)
    if (!std::isfinite(v)) v = 0;
  return w;
}

}  // namespace

CanonicalShape Canonicalize(const Points& image, const std::vector<cv::Point3d>& prior,
                            const std::vector<int>& rigid, const PointTrust& trust) {
  CanonicalShape out;
  std::vector<cv::Point3d> world;
  Points seen;
  std::vector<double> weight;
  for (int k : rigid)
    if (IsKnown(image[k]))
      world.push_back(prior[k]), seen.push_back(image[k]), weight.push_back(trust.Of(k));
  if (world.size() < 4) return out;
  try {
    out.camera = FitOrthoCamera(world, seen, weight);
    // One trim: a rigid point far off both the others' fit and the camera's (a tracker's
    // wild point) is left out and the camera fitted again.
    std::vector<double> error;
    for (size_t i = 0; i < world.size(); ++i)
      error.push_back(cv::norm(out.camera.Project(world[i]) - seen[i]));
    const double limit = 3.0 * Median(error) + 1.0;
    std::vector<cv::Point3d> kept_world;
    Points kept;
    std::vector<double> kept_weight;
    for (size_t i = 0; i < world.size(); ++i)
      if (error[i] <= limit)
        kept_world.push_back(world[i]), kept.push_back(seen[i]), kept_weight.push_back(weight[i]);
    if (kept.size() < world.size() && kept.size() >= 5)
      out.camera = FitOrthoCamera(kept_world, kept, kept_weight);
  } catch (const RunError&) {
    return out;
  }
  const cv::Matx33d& r = out.camera.rotation;
  const double s = out.camera.scale;
  const cv::Matx22d a(r(0, 0), r(0, 1), r(1, 0), r(1, 1));
  const double det = cv::determinant(a);
  if (!std::isfinite(s) || s <= 0 || std::abs(det) < 0.2) return out;  // turned too far
  const cv::Matx22d inv = a.inv();
  out.shape.assign(image.size(), cv::Point2d(NAN, NAN));
  for (size_t k = 0; k < image.size(); ++k) {
    if (!IsKnown(image[k])) continue;
    const double z = prior[k].z;
    const cv::Vec2d b((image[k].x - out.camera.centre.x) / s - r(0, 2) * z,
                      (image[k].y - out.camera.centre.y) / s - r(1, 2) * z);
    const cv::Vec2d xy = inv * b;
    out.shape[k] = {xy[0], xy[1]};
  }
  out.ok = true;
  return out;
}

PerformerNeutral NeutralOfFrame(int64_t frame, const Points& image,
                                const std::vector<cv::Point3d>& prior,
                                const std::vector<int>& rigid, const FaceLayout& layout) {
  PerformerNeutral n;
  const CanonicalShape c = Canonicalize(image, prior, rigid);
  if (!c.ok) return n;
  n.shape = c.shape;
  for (size_t k = 0; k < prior.size(); ++k)
    n.shape3d.emplace_back(IsKnown(c.shape[k]) ? c.shape[k].x : prior[k].x,
                           IsKnown(c.shape[k]) ? c.shape[k].y : prior[k].y, prior[k].z);
  n.region_frames.assign(layout.regions.size(), frame);
  n.frames = 1;
  n.given_frame = frame;
  return n;
}

namespace {

// Per region, the frames (indices into `shapes`) where it is least deformed.
std::vector<std::vector<size_t>> RestFrames(const std::vector<Points>& shapes,
                                            const FaceLayout& layout) {
  const size_t n_regions = layout.regions.size();
  std::vector<std::vector<double>> activity(n_regions, std::vector<double>(shapes.size(), 0.0));
  std::vector<double> share(n_regions, 0.5);
  if (layout.has_features()) {
    std::vector<double> eyes_apart;
    for (const auto& s : shapes)
      if (AllKnown(s, layout.eyes[0]) && AllKnown(s, layout.eyes[1]))
        eyes_apart.push_back(EyeDistance(s, layout));
    const double unit = 0.02 * (eyes_apart.empty() ? 1.0 : Median(eyes_apart));
    std::vector<double> opening, width, lift, eyes, brows;
    for (const auto& s : shapes) {
      opening.push_back(MouthOpening(s, layout));
      width.push_back(MouthWidth(s, layout));
      lift.push_back(CornerLift(s, layout));
      eyes.push_back(EyeOpening(s, layout));
      brows.push_back(BrowHeight(s, layout));
    }
    // The mouth rests closed: at the opening of its calmest tenth of frames (share[mouth]).
    // Frames that read more closed than that are no calmer: a mouth closes no further than
    // closed, and such a reading is the tracker's (lips held together as they part).
    const double rest_share = 0.1;
    const auto o = Deviation(opening, unit, Quantile(Known(opening), rest_share));
    // Of the closed frames, a lower-middle width and corner height: talking stretches the
    // mouth both wider and narrower than it rests, a closed smile makes it wider and lifts
    // the corners.
    std::vector<double> closed_width, closed_lift;
    const double closed = Quantile(std::vector<double>(o.begin(), o.end()), 0.3);
    for (size_t f = 0; f < shapes.size(); ++f)
      if (o[f] <= closed) closed_width.push_back(width[f]), closed_lift.push_back(lift[f]);
    const auto w = Deviation(width, unit, Quantile(closed_width, 0.25)),
               c = Deviation(lift, unit, Quantile(closed_lift, 0.25));
    const int mouth = layout.region("mouth"), eye = layout.region("eyes"),
              brow = layout.region("brows");
    for (size_t f = 0; f < shapes.size(); ++f) activity[mouth][f] = o[f] + w[f] + c[f];
    // The lids rest open: what moves them from rest is mostly closing (blinks, squints, a
    // smile's cheeks, a frown), seldom widening, so their rest is an upper quantile of the
    // clip's openings, not its median (a performer who frowns through half the clip rests
    // with the eyes wider than the median frame).
    activity[eye] = Deviation(eyes, unit, Quantile(Known(eyes), kLidRestQuantile));
    activity[brow] = Deviation(brows, unit);
    share[mouth] = rest_share;
    share[eye] = share[brow] = 0.4;
  }
  std::vector<std::vector<size_t>> rest(n_regions);
  for (size_t r = 0; r < n_regions; ++r) rest[r] = Calmest(activity[r], share[r]);
  return rest;
}

// The depth of one point that makes its canonical position the same in every frame it is
// seen in: canonical(z) = c - d z per frame, so z is the regression of c on d; pulled toward
// `prior` where the head barely turns (d hardly varies).
double ConsistentDepth(const std::vector<cv::Point2d>& c, const std::vector<cv::Point2d>& d,
                       double prior) {
  const double n = double(c.size());
  if (c.size() < 2) return prior;
  cv::Point2d cm(0, 0), dm(0, 0);
  for (size_t f = 0; f < c.size(); ++f) cm += c[f] * (1 / n), dm += d[f] * (1 / n);
  double num = 0, den = 0;
  for (size_t f = 0; f < c.size(); ++f) {
    num += (d[f] - dm).dot(c[f] - cm);
    den += (d[f] - dm).dot(d[f] - dm);
  }
  // About five degrees of turn across the frames before the clip outweighs the prior.
  const double pull = 0.01 * n;
  return (num + pull * prior) / (den + pull);
}

}  // namespace

PerformerNeutral EstimatePerformerNeutral(const std::vector<int64_t>& frames,
                                          const std::vector<Points>& images,
                                          const std::vector<cv::Point3d>& prior,
                                          const std::vector<int>& rigid, const FaceLayout& layout) {
  PerformerNeutral out;
  const size_t n_points = prior.size();
  std::vector<cv::Point3d> shape = prior;
  // A few rounds: the pose taken out with the current shape, the rest frames found, their
  // median canonical shape and the depths that make it hold at every pose.
  for (int round = 0; round < 3; ++round) {
    std::vector<CanonicalShape> canonical;
    std::vector<size_t> used;  // indices into frames
    for (size_t f = 0; f < images.size(); ++f) {
      CanonicalShape c = Canonicalize(images[f], shape, rigid);
      if (c.ok) canonical.push_back(std::move(c)), used.push_back(f);
    }
    if (canonical.empty()) return {};
    std::vector<Points> shapes;
    for (const auto& c : canonical) shapes.push_back(c.shape);
    const auto rest = RestFrames(shapes, layout);
    out.shape.assign(n_points, cv::Point2d(NAN, NAN));
    out.region_frames.assign(layout.regions.size(), -1);
    for (size_t r = 0; r < rest.size(); ++r)
      if (!rest[r].empty()) out.region_frames[r] = frames[used[rest[r].front()]];
    std::vector<cv::Point3d> next = shape;
    for (size_t k = 0; k < n_points; ++k) {
      std::vector<double> xs, ys;
      std::vector<cv::Point2d> cs, ds;
      for (size_t i : rest[layout.main_region(static_cast<int>(k))]) {
        const CanonicalShape& c = canonical[i];
        if (!IsKnown(c.shape[k])) continue;
        xs.push_back(c.shape[k].x), ys.push_back(c.shape[k].y);
        // canonical(z) = c - d z, with d the camera's depth column taken back.
        const cv::Matx33d& r = c.camera.rotation;
        const cv::Matx22d inv = cv::Matx22d(r(0, 0), r(0, 1), r(1, 0), r(1, 1)).inv();
        const cv::Vec2d dk = inv * cv::Vec2d(r(0, 2), r(1, 2));
        ds.emplace_back(dk[0], dk[1]);
        cs.push_back(c.shape[k] + cv::Point2d(dk[0], dk[1]) * shape[k].z);
      }
      if (xs.empty()) continue;
      out.shape[k] = {Median(xs), Median(ys)};
      next[k] = {out.shape[k].x, out.shape[k].y, ConsistentDepth(cs, ds, prior[k].z)};
    }
    shape = next;
    out.frames = static_cast<int>(canonical.size());
  }
  out.shape3d = shape;
  return out;
}

ExpressionTransfer::ExpressionTransfer(FaceLayout layout, Points subject_neutral,
                                       std::vector<Points> expressions, int neutral_expression,
                                       std::vector<double> point_weights, TransferOptions options)
    : layout_(std::move(layout)),
      subject_neutral_(std::move(subject_neutral)),
      neutral_(neutral_expression),
      point_weights_(std::move(point_weights)),
      options_(options) {
  const size_t n = subject_neutral_.size();
  for (const auto& e : expressions) {
    Points offset(n);
    for (size_t k = 0; k < n; ++k) offset[k] = e[k] - subject_neutral_[k];
    offsets_.push_back(std::move(offset));
  }
  // Motion beyond the rig stays within what a face does: the mouth opens by about half the
  // eyes' distance, lids and brows move less.
  size_ = layout_.has_features() ? EyeDistance(subject_neutral_, layout_)
                                 : 2.0 * ShapeSize(subject_neutral_);
  const double size = size_;
  // The lids and brows (the fast regions) move less than the mouth: their dead zone is a
  // little narrower, and sharper (Transfer). A blink moves the upper lid by the whole opening
  // (0.1-0.2 of the eyes' distance, more on wide eyes), and brows rise by up to a quarter of it.
  std::vector<double> region_limit(layout_.regions.size(), 0.3);
  std::vector<double> region_noise(layout_.regions.size(), kMotionNoise);
  if (layout_.has_features()) {
    region_limit[layout_.region("mouth")] = 0.5;
    region_limit[layout_.region("eyes")] = 0.25;
    region_limit[layout_.region("brows")] = 0.3;
    region_noise[layout_.region("eyes")] = region_noise[layout_.region("brows")] =
        kUpperFaceNoise * kMotionNoise;
  }
  fast_.assign(layout_.regions.size(), false);
  for (size_t r = 0; r < fast_.size(); ++r)
    fast_[r] = layout_.regions[r] == "eyes" || layout_.regions[r] == "brows";
  limit_.assign(n, 0.0);
  noise_.assign(n, 0.0);
  upper_.assign(n, 0.0);
  for (size_t k = 0; k < n; ++k)
    for (size_t r = 0; r < region_limit.size(); ++r) {
      limit_[k] += layout_.membership[k][r] * region_limit[r] * size;
      noise_[k] += layout_.membership[k][r] * region_noise[r] * size;
      if (fast_[r]) upper_[k] += layout_.membership[k][r];
    }
  // The jaw's outline shares the eyes' region near the ears, but it is a silhouette that
  // slides as the head turns: the mouth's dead zone, and its noise, there.
  for (int k : layout_.jaw) upper_[k] = 0, noise_[k] = kMotionNoise * size;
  scale_.assign(n, cv::Point2d(1, 1));
  lid_pairs_ = LidPairs(layout_);
  closing_pairs_ = LipPairs(layout_);
  closing_pairs_.insert(closing_pairs_.end(), lid_pairs_.begin(), lid_pairs_.end());
  activity_.assign(layout_.regions.size(), std::vector<double>(offsets_.size(), 0.0));
  for (size_t r = 0; r < layout_.regions.size(); ++r)
    for (size_t e = 0; e < offsets_.size(); ++e)
      for (size_t k = 0; k < n; ++k)
        activity_[r][e] += layout_.membership[k][r] * offsets_[e][k].dot(offsets_[e][k]);
}

void ExpressionTransfer::SetPerformerNeutral(const Points& neutral, bool scale_regions) {
  performer_neutral_ = neutral;
  const size_t n = subject_neutral_.size();
  std::vector<double> region_scale(layout_.regions.size(), 1.0);
  if (scale_regions) {
    auto ratio = [](double subject, double performer) {
      const double r = subject / performer;
      return std::isfinite(r) && r > 0 ? std::clamp(r, 0.7, 1.4) : 1.0;
    };
    const Points& s = subject_neutral_;
    const Points& p = performer_neutral_;
    if (layout_.has_features()) {
      region_scale[layout_.region("mouth")] = ratio(MouthWidth(s, layout_), MouthWidth(p, layout_));
      region_scale[layout_.region("eyes")] = ratio(EyeWidth(s, layout_), EyeWidth(p, layout_));
      region_scale[layout_.region("brows")] = ratio(BrowHeight(s, layout_), BrowHeight(p, layout_));
    } else {
      region_scale[0] = ratio(ShapeSize(s), ShapeSize(p));
    }
  }
  // Up and down, the lids move by the eyes' openings' ratio: a blink closes the subject's
  // eye, whatever its height against the performer's. Closing, by more: the tracker's lid
  // points sit on the lashes, and a shut eye reads about a third as open as at rest
  // (kShutReading), so that reading is taken for shut.
  std::vector<double> region_scale_y = region_scale;
  if (scale_regions && layout_.has_features()) {
    const double s = EyeOpening(subject_neutral_, layout_),
                 p = EyeOpening(performer_neutral_, layout_);
    const double r = s / p;
    if (std::isfinite(r) && r > 0) region_scale_y[layout_.region("eyes")] = std::clamp(r, 0.7, 1.4);
  }
  shut_gain_ = scale_regions && layout_.has_features() ? 1 / (1 - kShutReading) : 1.0;
  for (size_t k = 0; k < n; ++k) {
    double sx = 0, sy = 0;
    for (size_t r = 0; r < region_scale.size(); ++r) {
      sx += layout_.membership[k][r] * region_scale[r];
      sy += layout_.membership[k][r] * region_scale_y[r];
    }
    scale_[k] = {sx, sy};
  }
}

std::vector<double> ExpressionTransfer::FitRegion(int region, const Points& target,
                                                  const std::vector<double>& point_weights,
                                                  bool ridge) const {
  const int n_expr = static_cast<int>(offsets_.size());
  std::vector<int> others;
  for (int e = 0; e < n_expr; ++e)
    if (e != neutral_) others.push_back(e);
  const int m = static_cast<int>(others.size());
  std::vector<double> weights(n_expr, 0.0);
  weights[neutral_] = 1.0;
  if (m == 0) return weights;
  cv::Mat h = cv::Mat::zeros(m, m, CV_64F), g = cv::Mat::zeros(m, 1, CV_64F);
  for (size_t k = 0; k < target.size(); ++k) {
    const double c = layout_.membership[k][region] * point_weights[k];
    if (c <= 0 || !IsKnown(target[k])) continue;
    for (int i = 0; i < m; ++i) {
      const cv::Point2d& oi = offsets_[others[i]][k];
      g.at<double>(i) += c * oi.dot(target[k]);
      for (int j = 0; j < m; ++j) h.at<double>(i, j) += c * oi.dot(offsets_[others[j]][k]);
    }
  }
  // The ridge: as if every point of the region asked for no motion, with the weight of a
  // motion of `ridge` eye distances. An expression that moves the region much less than
  // that (a smile's brows) keeps its weight there near zero instead of following noise.
  double mass = 0;
  for (size_t k = 0; k < target.size(); ++k)
    if (IsKnown(target[k])) mass += layout_.membership[k][region] * point_weights[k];
  const double unit = ridge ? options_.ridge * size_ : 0.0;
  for (int i = 0; i < m; ++i) h.at<double>(i, i) += unit * unit * mass + 1e-12;
  const double x = options_.max_extrapolation;
  const std::vector<double> w = SolveBoundedQuadratic(h, g, -x, 1 + x, 1 + x);
  double total = 0;
  for (int j = 0; j < m; ++j) weights[others[j]] = w[j], total += w[j];
  weights[neutral_] = 1.0 - total;
  return weights;
}

std::vector<std::vector<double>> ExpressionTransfer::PointMix(
    const std::vector<std::vector<double>>& region_weights) const {
  const size_t n = subject_neutral_.size(), n_expr = offsets_.size();
  std::vector<std::vector<double>> mix(n, std::vector<double>(n_expr, 0.0));
  for (size_t k = 0; k < n; ++k)
    for (size_t r = 0; r < region_weights.size(); ++r)
      for (size_t e = 0; e < n_expr; ++e)
        mix[k][e] += layout_.membership[k][r] * region_weights[r][e];
  return mix;
}

std::vector<double> ExpressionTransfer::OverallMix(
    const std::vector<std::vector<double>>& region_weights) const {
  // Each expression's weight where it acts: its regions' weights, each by how much the
  // expression moves that region (a smile's weight is the mouth's).
  const size_t n_expr = offsets_.size();
  std::vector<double> overall(n_expr, 0.0);
  double others = 0;
  for (size_t e = 0; e < n_expr; ++e) {
    if (static_cast<int>(e) == neutral_) continue;
    double sum = 0, total = 0;
    for (size_t r = 0; r < region_weights.size(); ++r)
      sum += activity_[r][e] * region_weights[r][e], total += activity_[r][e];
    if (total <= 0) {  // an expression that moves nothing: the plain mean
      for (size_t r = 0; r < region_weights.size(); ++r) sum += region_weights[r][e];
      total = double(region_weights.size());
    }
    overall[e] = sum / total;
    others += overall[e];
  }
  overall[neutral_] = 1.0 - others;
  return overall;
}

TransferResult ExpressionTransfer::Imposed(
    const std::vector<std::vector<double>>& region_weights) const {
  TransferResult out;
  out.region_weights = out.geometry_weights = region_weights;
  out.motion.assign(subject_neutral_.size(), cv::Point2d(0, 0));
  return out;
}

TransferResult ExpressionTransfer::Transfer(const Points& performer,
                                            const PointTrust& trust) const {
  const size_t n = subject_neutral_.size();
  std::vector<double> weights = point_weights_;
  for (size_t k = 0; k < n; ++k) weights[k] *= trust.Of(k);
  // The performer's motion from rest, in the subject's proportions.
  Points target(n, cv::Point2d(NAN, NAN));
  for (size_t k = 0; k < n; ++k)
    if (IsKnown(performer[k]) && IsKnown(performer_neutral_[k])) {
      const cv::Point2d d = performer[k] - performer_neutral_[k];
      target[k] = {scale_[k].x * d.x, scale_[k].y * d.y};
    }
  if (shut_gain_ != 1)
    for (const auto& [upper, lower] : lid_pairs_)
      for (const auto& [k, closing] : {std::pair{upper, 1.0}, std::pair{lower, -1.0}})
        if (IsKnown(target[k]) && target[k].y * closing > 0) target[k].y *= shut_gain_;
  // The weights choose the texture: pulled toward neutral where the rig's expressions move
  // a region less than noise does. The geometry takes the plain fit, so that what the rig
  // can show it shows exactly; the rest is motion.
  TransferResult out;
  for (size_t r = 0; r < layout_.regions.size(); ++r) {
    out.region_weights.push_back(FitRegion(static_cast<int>(r), target, weights, true));
    out.geometry_weights.push_back(FitRegion(static_cast<int>(r), target, weights, false));
  }
  // What the weights leave: motion the rig's photos do not show, bounded.
  const auto mix = PointMix(out.geometry_weights);
  Points shown(n, cv::Point2d(0, 0));
  for (size_t k = 0; k < n; ++k)
    for (size_t e = 0; e < offsets_.size(); ++e) shown[k] += mix[k][e] * offsets_[e][k];
  out.motion.assign(n, cv::Point2d(0, 0));
  for (size_t k = 0; k < n; ++k) {
    if (!IsKnown(target[k])) continue;
    // Motion near a tracker's noise is left out. The lids and brows pass larger motion
    // nearly whole (a dead zone that starts smoothly: length * q / (1 + q), q = (length /
    // noise)^4, which takes a blink's lids at 0.1 of the eyes' distance whole where
    // subtracting the noise left 75%); the mouth, whose small motion at rest (lips
    // settling, a breath) would carry the performer's shape into the subject's, keeps the
    // noise subtracted, and points between share by membership. The jaw line, a silhouette
    // that slides as the head turns, moves by its weight (and where it is hidden behind the
    // outline, hardly).
    cv::Point2d m = target[k] - shown[k];
    const double length = cv::norm(m);
    if (length <= 0) continue;
    const double q = std::pow(length / noise_[k], 4);
    const double passed =
        upper_[k] * length * q / (1 + q) + (1 - upper_[k]) * std::max(0.0, length - noise_[k]);
    m *= options_.motion_gain * weights[k] * std::min(passed, limit_[k]) / length;
    out.motion[k] = m;
    if (passed > limit_[k] && weights[k] > 0) {
      out.cut.resize(n, false);
      out.cut[k] = true;
    }
  }
  KeepClosedPairsApart(shown, &out.motion);
  // Lids or lips that close whole lose nothing to the bound.
  if (!out.cut.empty())
    for (const auto& [upper, lower] : closing_pairs_) {
      const double up = subject_neutral_[upper].y + shown[upper].y + out.motion[upper].y;
      const double low = subject_neutral_[lower].y + shown[lower].y + out.motion[lower].y;
      if (low - up <= 1e-6 * size_) out.cut[upper] = out.cut[lower] = false;
    }
  return out;
}

Points ExpressionTransfer::Displacement(const TransferResult& result) const {
  const size_t n = subject_neutral_.size();
  const auto mix = PointMix(result.geometry_weights);
  Points out(n, cv::Point2d(0, 0));
  for (size_t k = 0; k < n; ++k) {
    for (size_t e = 0; e < offsets_.size(); ++e) out[k] += mix[k][e] * offsets_[e][k];
    if (k < result.motion.size()) out[k] += result.motion[k];
  }
  return out;
}

std::vector<double> ExpressionTransfer::RegionChange(const TransferResult& now,
                                                     const TransferResult& before) const {
  const Points a = Displacement(now), b = Displacement(before);
  std::vector<double> change(layout_.regions.size(), 0.0);
  for (size_t r = 0; r < change.size(); ++r) {
    double sum = 0, mass = 0, fastest = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      const double m = layout_.membership[k][r], d = cv::norm(a[k] - b[k]);
      sum += m * d * d, mass += m;
      fastest = std::max(fastest, m * d);
    }
    change[r] = (fast_[r] ? fastest : mass > 0 ? std::sqrt(sum / mass) : 0.0) / size_;
  }
  return change;
}

void ExpressionTransfer::KeepClosedPairsApart(const Points& shown, Points* motion) const {
  // Lips and lids close, they do not pass through each other: a performer resting with the
  // mouth a little open makes every closed frame "more closed than rest".
  for (const auto& [upper, lower] : closing_pairs_) {
    const cv::Point2d up = subject_neutral_[upper] + shown[upper] + (*motion)[upper];
    const cv::Point2d low = subject_neutral_[lower] + shown[lower] + (*motion)[lower];
    if (low.y >= up.y) continue;
    const double meet = 0.5 * (up.y + low.y);
    (*motion)[upper].y += meet - up.y;
    (*motion)[lower].y += meet - low.y;
  }
}

namespace {

// The mean motion of a region's points that were cut, weighed by membership; none uncut.
std::optional<cv::Point2d> CutMean(const FaceLayout& l, const TransferResult& r, int region) {
  if (region < 0) return std::nullopt;
  cv::Point2d sum(0, 0);
  double mass = 0;
  for (size_t k = 0; k < r.cut.size(); ++k)
    if (r.cut[k]) sum += l.membership[k][region] * r.motion[k], mass += l.membership[k][region];
  if (mass < 0.5) return std::nullopt;
  return sum * (1.0 / mass);
}

}  // namespace

// Each region's two directions, as said, with the photo that would show them: the first of
// a pair where the region's points move up (or the mouth opens), the second otherwise.
struct CutKind {
  const char* region;
  const char* said[2];
  const char* photo[2];
};
constexpr CutKind kCutKinds[] = {
    {"mouth",
     {"the mouth opens wider", "the mouth stretches further"},
     {"a photo with the mouth open wide", "a photo with a broad smile"}},
    {"eyes",
     {"the eyes open wider", "the lids close further"},
     {"a photo with the eyes wide open", "a photo with the eyes shut"}},
    {"brows",
     {"the brows rise higher", "the brows lower further"},
     {"a photo with the brows raised", "a photo frowning"}}};

std::vector<std::string> CutMotion(const FaceLayout& l, const TransferResult& r) {
  if (r.cut.empty() || !l.has_features()) return {};
  std::vector<std::string> out;
  for (const CutKind& kind : kCutKinds) {
    const auto m = CutMean(l, r, l.region(kind.region));
    if (!m) continue;
    const bool first = std::string(kind.region) == "mouth"
                           ? r.motion[l.lip_centres[1]].y > r.motion[l.lip_centres[0]].y
                           : m->y < 0;
    out.push_back(kind.said[first ? 0 : 1]);
  }
  return out;
}

std::string PhotoThatHelps(const std::string& cut) {
  for (const CutKind& kind : kCutKinds)
    for (int d = 0; d < 2; ++d)
      if (cut == kind.said[d]) return kind.photo[d];
  return "a photo of that expression";
}

}  // namespace retarget
