#include "stages/rig/factorization.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "face/head_pose.h"

namespace retarget {
namespace {

// Coefficients of a^T L b in the six unknowns of a symmetric L.
cv::Vec<double, 6> Quadratic(const cv::Vec3d& a, const cv::Vec3d& b) {
  return {a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[0] * b[2] + a[2] * b[0],
          a[1] * b[1], a[1] * b[2] + a[2] * b[1], a[2] * b[2]};
}

cv::Matx33d Symmetric(const double* l) {
  return {l[0], l[1], l[2], l[1], l[3], l[4], l[2], l[4], l[5]};
}

}  // namespace

cv::Matx33d RotationFromRows(const cv::Vec3d& a, const cv::Vec3d& b, double* scale) {
  *scale = (cv::norm(a) + cv::norm(b)) / 2.0;
  // Polar decomposition of the 2x3 rows via SVD: nearest matrix with orthonormal rows.
  cv::Matx23d rows(a[0], a[1], a[2], b[0], b[1], b[2]);
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(rows), w, u, vt);
  cv::Mat ortho = u * vt.rowRange(0, 2);
  const cv::Vec3d r1(ortho.at<double>(0, 0), ortho.at<double>(0, 1), ortho.at<double>(0, 2));
  const cv::Vec3d r2(ortho.at<double>(1, 0), ortho.at<double>(1, 1), ortho.at<double>(1, 2));
  const cv::Vec3d r3 = r1.cross(r2);
  return {r1[0], r1[1], r1[2], r2[0], r2[1], r2[2], r3[0], r3[1], r3[2]};
}

cv::Matx33d MeanRotation(const std::vector<cv::Matx33d>& rotations) {
  cv::Matx33d sum = cv::Matx33d::zeros();
  for (const auto& r : rotations) sum += r;
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(sum), w, u, vt);
  cv::Mat d = cv::Mat::eye(3, 3, CV_64F);
  d.at<double>(2, 2) = cv::determinant(u * vt) < 0 ? -1 : 1;
  return cv::Matx33d(cv::Mat(u * d * vt));
}

double DepthRatio(const std::vector<cv::Point3d>& points, const cv::Matx33d& view) {
  std::vector<cv::Vec3d> seen;
  cv::Vec3d mean(0, 0, 0);
  for (const auto& p : points) {
    seen.push_back(view * cv::Vec3d(p.x, p.y, p.z));
    mean += seen.back();
  }
  mean *= 1.0 / static_cast<double>(seen.size());
  double across = 0, depth = 0;
  for (const auto& v : seen) {
    const cv::Vec3d d = v - mean;
    across += (d[0] * d[0] + d[1] * d[1]) / 2, depth += d[2] * d[2];
  }
  return across > 0 ? std::sqrt(depth / across) : 0;
}

cv::Point2d OrthoCamera::Project(const cv::Point3d& x) const {
  const cv::Vec3d c = rotation * cv::Vec3d(x.x, x.y, x.z);
  return {scale * c[0] + centre.x, scale * c[1] + centre.y};
}

namespace {
double WeightOf(const std::vector<double>& weights, size_t k) {
  return k < weights.size() ? weights[k] : 1.0;
}
}  // namespace

cv::Matx<double, 2, 4> FitAffineCamera(const std::vector<cv::Point3d>& world, const Points& image,
                                       const std::vector<double>& weights) {
  std::vector<int> use;
  for (size_t k = 0; k < world.size() && k < image.size(); ++k)
    if (IsKnown(image[k]) && WeightOf(weights, k) > 0) use.push_back(static_cast<int>(k));
  if (use.size() < 4) throw RunError("a camera fit needs four or more known points");
  cv::Mat a(static_cast<int>(use.size()), 4, CV_64F), b(static_cast<int>(use.size()), 2, CV_64F);
  for (int r = 0; r < a.rows; ++r) {
    const cv::Point3d& x = world[use[r]];
    const double w = std::sqrt(WeightOf(weights, use[r]));  // of the squared error
    a.at<double>(r, 0) = w * x.x, a.at<double>(r, 1) = w * x.y, a.at<double>(r, 2) = w * x.z;
    a.at<double>(r, 3) = w;
    b.at<double>(r, 0) = w * image[use[r]].x, b.at<double>(r, 1) = w * image[use[r]].y;
  }
  cv::SVD svd(a);
  if (svd.w.at<double>(3) <= 1e-9 * svd.w.at<double>(0))
    throw RunError("a camera fit needs points that are not all in one plane");
  cv::Mat sol;
  svd.backSubst(b, sol);  // 4 x 2
  cv::Matx<double, 2, 4> camera;
  for (int i = 0; i < 4; ++i)
    camera(0, i) = sol.at<double>(i, 0), camera(1, i) = sol.at<double>(i, 1);
  return camera;
}

OrthoCamera FitOrthoCamera(const std::vector<cv::Point3d>& world, const Points& image,
                           const std::vector<double>& weights) {
  const cv::Matx<double, 2, 4> affine = FitAffineCamera(world, image, weights);
  OrthoCamera camera;
  camera.rotation = RotationFromRows({affine(0, 0), affine(0, 1), affine(0, 2)},
                                     {affine(1, 0), affine(1, 1), affine(1, 2)}, &camera.scale);
  // The centre that fits best with the orthonormal rows.
  cv::Point2d sum(0, 0);
  double total = 0;
  for (size_t k = 0; k < world.size() && k < image.size(); ++k) {
    const double w = WeightOf(weights, k);
    if (!IsKnown(image[k]) || w <= 0) continue;
    const cv::Vec3d c = camera.rotation * cv::Vec3d(world[k].x, world[k].y, world[k].z);
    sum += w * (image[k] - cv::Point2d(camera.scale * c[0], camera.scale * c[1]));
    total += w;
  }
  camera.centre = sum * (1.0 / total);
  return camera;
}

Similarity3 AlignSimilarity(const std::vector<cv::Point3d>& src,
                            const std::vector<cv::Point3d>& dst) {
  const size_t n = std::min(src.size(), dst.size());
  cv::Point3d ms(0, 0, 0), md(0, 0, 0);
  for (size_t k = 0; k < n; ++k) ms += src[k], md += dst[k];
  ms *= 1.0 / static_cast<double>(n), md *= 1.0 / static_cast<double>(n);
  cv::Matx33d cov = cv::Matx33d::zeros();
  double var = 0;
  for (size_t k = 0; k < n; ++k) {
    const cv::Vec3d s(src[k] - ms), d(dst[k] - md);
    cov += d * s.t();
    var += s.dot(s);
  }
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(cov), w, u, vt);
  const double det = cv::determinant(u * vt);
  cv::Mat d = cv::Mat::eye(3, 3, CV_64F);
  d.at<double>(2, 2) = det < 0 ? -1 : 1;
  Similarity3 out;
  out.rotation = cv::Matx33d(cv::Mat(u * d * vt));
  const double trace = w.at<double>(0) + w.at<double>(1) + d.at<double>(2, 2) * w.at<double>(2);
  out.scale = var > 0 ? trace / var : 1.0;
  out.translation = cv::Vec3d(md) - out.scale * (out.rotation * cv::Vec3d(ms));
  double sum = 0;
  for (size_t k = 0; k < n; ++k) {
    const cv::Vec3d e =
        out.scale * (out.rotation * cv::Vec3d(src[k])) + out.translation - cv::Vec3d(dst[k]);
    sum += e.dot(e);
  }
  out.residual = std::sqrt(sum / static_cast<double>(n));
  return out;
}

namespace {

// Cameras and shape after the metric upgrade by L (Q Q^T = L), in the reference photo's camera
// frame with its scale as the unit.
struct MetricShape {
  bool valid = false;  // false: L is not positive definite
  std::vector<cv::Matx33d> rotations;
  std::vector<double> scales;
  std::vector<cv::Point3d> points;
};

// `clamp`: make L positive definite by clamping its eigenvalues (noise, or an undetermined L);
// else a non-positive-definite L gives an invalid result.
MetricShape Upgrade(const cv::Mat& motion, const cv::Mat& shape, cv::Matx33d l, int reference,
                    bool clamp) {
  MetricShape out;
  if (cv::trace(l) < 0) l = -l;
  cv::Mat eval, evec;
  cv::eigen(cv::Mat(l), eval, evec);  // rows of evec are eigenvectors, largest first
  const double largest = std::max(eval.at<double>(0), 1e-12);
  if (!clamp && eval.at<double>(2) <= 1e-9 * largest) return out;
  cv::Mat q = cv::Mat::zeros(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i) {
    const double e = std::max(eval.at<double>(i), 1e-6 * largest);
    for (int j = 0; j < 3; ++j) q.at<double>(j, i) = evec.at<double>(i, j) * std::sqrt(e);
  }
  const cv::Mat m = motion * q;       // metric motion
  const cv::Mat s = q.inv() * shape;  // metric shape
  const int f_count = motion.rows / 2;
  out.rotations.resize(f_count);
  out.scales.resize(f_count);
  for (int f = 0; f < f_count; ++f)
    out.rotations[f] = RotationFromRows(cv::Vec3d(m.ptr<double>(2 * f)),
                                        cv::Vec3d(m.ptr<double>(2 * f + 1)), &out.scales[f]);
  // Head frame = the reference photo's camera frame; its scale becomes the shape's unit.
  const cv::Matx33d ref = out.rotations[reference];
  const double ref_scale = out.scales[reference];
  for (int k = 0; k < s.cols; ++k) {
    const cv::Vec3d p = ref * cv::Vec3d(s.at<double>(0, k), s.at<double>(1, k), s.at<double>(2, k));
    out.points.emplace_back(p[0] * ref_scale, p[1] * ref_scale, p[2] * ref_scale);
  }
  for (int f = 0; f < f_count; ++f) {
    out.rotations[f] = out.rotations[f] * ref.t();
    out.scales[f] /= ref_scale;
  }
  out.valid = true;
  return out;
}

// The shape's depth ratio seen from halfway between the photos.
double MidwayDepthRatio(const MetricShape& m) {
  return DepthRatio(m.points, MeanRotation(m.rotations));
}

// The largest angle between two photos' cameras, in degrees.
double Spread(const MetricShape& m) {
  double widest = 0;
  for (const auto& a : m.rotations)
    for (const auto& b : m.rotations) widest = std::max(widest, AngleBetween(a, b));
  return widest;
}

// Two distinct poses leave L = cos(phi) L1 + sin(phi) L2 free (the bas-relief ambiguity:
// depth trades against the angle between the views). The member whose depth ratio is the
// assumed one; of the two such (one each side of the shallowest), the one with the smaller
// angle between the photos, as photos turned less than 90 degrees apart give.
MetricShape AssumeDepth(const cv::Mat& motion, const cv::Mat& shape, const cv::Matx33d& l1,
                        const cv::Matx33d& l2, const FactorizationOptions& options) {
  const auto member = [&](double phi) {
    return Upgrade(motion, shape, std::cos(phi) * l1 + std::sin(phi) * l2, options.reference_photo,
                   false);
  };
  const double target = options.assumed_depth_ratio;
  constexpr int kSteps = 720;
  MetricShape nearest;
  double nearest_gap = 1e300, best_spread = 1e300, best_phi = NAN;
  double prev_phi = NAN, prev_gap = NAN;
  for (int i = 0; i < kSteps; ++i) {
    const double phi = M_PI * i / kSteps;
    const MetricShape m = member(phi);
    if (!m.valid) {
      prev_phi = NAN;
      continue;
    }
    const double gap = MidwayDepthRatio(m) - target;
    if (std::abs(gap) < nearest_gap) nearest_gap = std::abs(gap), nearest = m;
    if (std::isfinite(prev_phi) && (gap > 0) != (prev_gap > 0)) {
      // A crossing between prev_phi and phi: bisect it.
      double lo = prev_phi, hi = phi, lo_gap = prev_gap;
      for (int k = 0; k < 40; ++k) {
        const double mid = (lo + hi) / 2;
        const MetricShape mm = member(mid);
        const double g = mm.valid ? MidwayDepthRatio(mm) - target : lo_gap;
        if ((g > 0) == (lo_gap > 0))
          lo = mid, lo_gap = g;
        else
          hi = mid;
      }
      const MetricShape crossing = member((lo + hi) / 2);
      const double spread = crossing.valid ? Spread(crossing) : 1e300;
      if (spread < best_spread) best_spread = spread, best_phi = (lo + hi) / 2;
    }
    prev_phi = phi, prev_gap = gap;
  }
  if (std::isfinite(best_phi)) return member(best_phi);
  if (nearest.valid) return nearest;
  return Upgrade(motion, shape, l2, options.reference_photo, true);
}

// True when the shape's middle lies farther from the camera than its rim (a face seen from
// behind): depth against the squared distance from the centre across.
bool BulgesAway(const std::vector<cv::Point3d>& points) {
  const double n = static_cast<double>(points.size());
  cv::Point3d mean(0, 0, 0);
  for (const auto& p : points) mean += p * (1 / n);
  std::vector<double> r2;
  double mean_r2 = 0;
  for (const auto& p : points) {
    r2.push_back((p.x - mean.x) * (p.x - mean.x) + (p.y - mean.y) * (p.y - mean.y));
    mean_r2 += r2.back() / n;
  }
  double cov = 0;
  for (size_t k = 0; k < points.size(); ++k) cov += (r2[k] - mean_r2) * (points[k].z - mean.z);
  return cov < 0;
}

// The registered measurement matrix (2F x R): each photo's points about their centre
// (`centres`), x rows then y rows per photo.
cv::Mat MeasurementMatrix(const std::vector<Points>& photos, std::vector<cv::Point2d>* centres) {
  const int f_count = static_cast<int>(photos.size());
  const int r_count = static_cast<int>(photos[0].size());
  cv::Mat w(2 * f_count, r_count, CV_64F);
  for (int f = 0; f < f_count; ++f) {
    if (static_cast<int>(photos[f].size()) != r_count)
      throw RunError("factorization: photos with different numbers of rigid points");
    cv::Point2d centre(0, 0);
    for (const auto& p : photos[f]) {
      if (!IsKnown(p)) throw RunError("factorization needs every rigid point of every photo");
      centre += p;
    }
    centre *= 1.0 / r_count;
    centres->push_back(centre);
    for (int k = 0; k < r_count; ++k) {
      w.at<double>(2 * f, k) = photos[f][k].x - centre.x;
      w.at<double>(2 * f + 1, k) = photos[f][k].y - centre.y;
    }
  }
  return w;
}

// Metric constraints on the motion (2F x 3): per photo, |a|^2 - |b|^2 = 0 and a.b = 0 under
// L, as rows of six unknowns (L symmetric).
cv::Mat MetricConstraints(const cv::Mat& motion) {
  const int f_count = motion.rows / 2;
  cv::Mat constraints(2 * f_count, 6, CV_64F);
  for (int f = 0; f < f_count; ++f) {
    const cv::Vec3d a(motion.ptr<double>(2 * f)), b(motion.ptr<double>(2 * f + 1));
    const cv::Vec<double, 6> equal = Quadratic(a, a) - Quadratic(b, b);
    const cv::Vec<double, 6> ortho = Quadratic(a, b);
    for (int j = 0; j < 6; ++j) {
      constraints.at<double>(2 * f, j) = equal[j];
      constraints.at<double>(2 * f + 1, j) = ortho[j];
    }
  }
  return constraints;
}

// The depth mirror: z -> -z in the head frame with R -> D R D (D = diag(1, 1, -1)); by the
// point said to face the camera, else so that the face bulges toward it.
void ChooseDepthSign(int forward_point, MetricShape* shape) {
  std::vector<cv::Point3d>& points = shape->points;
  const bool mirrored = forward_point >= 0 && forward_point < static_cast<int>(points.size())
                            ? points[forward_point].z > 0
                            : BulgesAway(points);
  if (!mirrored) return;
  const cv::Matx33d d(1, 0, 0, 0, 1, 0, 0, 0, -1);
  for (auto& p : points) p.z = -p.z;
  for (auto& r : shape->rotations) r = d * r * d;
}

// RMS distance of the shape projected by each photo's camera to the photo's points.
double ReprojectionRms(const Factorization& f, const std::vector<Points>& photos) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < photos.size(); ++i)
    for (size_t k = 0; k < f.shape.size(); ++k, ++n) {
      const cv::Point3d& q = f.shape[k];
      const cv::Vec3d c = f.rotations[i] * cv::Vec3d(q.x, q.y, q.z);
      const cv::Point2d proj(f.scales[i] * c[0] + f.centres[i].x,
                             f.scales[i] * c[1] + f.centres[i].y);
      const cv::Point2d d = proj - photos[i][k];
      sum += d.dot(d);
    }
  return std::sqrt(sum / double(n));
}

}  // namespace

Factorization Factorize(const std::vector<Points>& photos, FactorizationOptions options) {
  const int f_count = static_cast<int>(photos.size());
  if (f_count < 2) throw RunError("factorization needs two or more photos");
  const int r_count = static_cast<int>(photos[0].size());
  if (r_count < 4) throw RunError("factorization needs four or more rigid points");
  if (options.reference_photo < 0 || options.reference_photo >= f_count)
    throw RunError("factorization: reference photo out of range");

  Factorization out;
  cv::SVD svd(MeasurementMatrix(photos, &out.centres));
  cv::Mat root = cv::Mat::zeros(3, 3, CV_64F);
  for (int i = 0; i < 3 && i < svd.w.rows; ++i)
    root.at<double>(i, i) = std::sqrt(svd.w.at<double>(i));
  const cv::Mat motion = svd.u.colRange(0, 3) * root;  // 2F x 3
  const cv::Mat shape = root * svd.vt.rowRange(0, 3);  // 3 x R

  cv::SVD metric(MetricConstraints(motion), cv::SVD::FULL_UV);
  // Determined when the null space is one-dimensional: the fifth singular value is clearly
  // above the sixth (zero for exact data).
  const int n_sv = metric.w.rows;
  const double s_max = metric.w.at<double>(0);
  const double s5 = n_sv >= 5 ? metric.w.at<double>(4) : 0.0;
  out.determined = n_sv >= 6 && s5 > 1e-6 * s_max;
  MetricShape chosen;
  if (!out.determined && std::isfinite(options.assumed_depth_ratio)) {
    chosen = AssumeDepth(motion, shape, Symmetric(metric.vt.ptr<double>(4)),
                         Symmetric(metric.vt.ptr<double>(5)), options);
    out.depth_assumed = true;
  } else {
    chosen =
        Upgrade(motion, shape, Symmetric(metric.vt.ptr<double>(5)), options.reference_photo, true);
  }
  ChooseDepthSign(options.forward_point, &chosen);
  out.rotations = chosen.rotations;
  out.scales = chosen.scales;
  out.shape = chosen.points;
  out.residual_px = ReprojectionRms(out, photos);
  return out;
}

}  // namespace retarget
