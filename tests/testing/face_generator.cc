#include "tests/testing/face_generator.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>
#include <random>

#include "stages/rig/mean_face.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget::testing {
namespace {

// The head: an ellipsoid; its front is the face.
constexpr double kCx = 0, kCy = -5, kCz = 55;
constexpr double kRx = 80, kRy = 115, kRz = 75;
constexpr double kStep = 2.0;         // mm between grid vertices
constexpr double kTexel = 0.25;       // mm per texel
constexpr double kLipCreaseMm = 2.5;  // the lips' fine creases, apart
constexpr double kU0 = -90, kV0 = -130, kUSize = 180, kVSize = 250;
const char* kExpressions[] = {"neutral", "smile", "open", "brows", "knit", "blink"};
constexpr int kCount = 6;

double EllipsoidZ(double x, double y) {
  const double q = 1 - std::pow((x - kCx) / kRx, 2) - std::pow((y - kCy) / kRy, 2);
  return q <= 0 ? kCz : kCz - kRz * std::sqrt(q);
}

// Thin-plate spline f: R^2 -> R^n through control points.
class Tps {
 public:
  Tps(const std::vector<cv::Point2d>& at, const std::vector<std::vector<double>>& values)
      : at_(at) {
    const int n = static_cast<int>(at.size()), dims = static_cast<int>(values[0].size());
    cv::Mat a = cv::Mat::zeros(n + 3, n + 3, CV_64F), b = cv::Mat::zeros(n + 3, dims, CV_64F);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) a.at<double>(i, j) = U(cv::norm(at[i] - at[j]));
      a.at<double>(i, n) = 1, a.at<double>(i, n + 1) = at[i].x, a.at<double>(i, n + 2) = at[i].y;
      a.at<double>(n, i) = 1, a.at<double>(n + 1, i) = at[i].x, a.at<double>(n + 2, i) = at[i].y;
      a.at<double>(i, i) += 1e-6;  // regularisation
      for (int d = 0; d < dims; ++d) b.at<double>(i, d) = values[i][d];
    }
    cv::solve(a, b, w_, cv::DECOMP_SVD);
  }
  std::vector<double> operator()(cv::Point2d p) const {
    const int n = static_cast<int>(at_.size());
    std::vector<double> out(w_.cols);
    for (int d = 0; d < w_.cols; ++d)
      out[d] = w_.at<double>(n, d) + w_.at<double>(n + 1, d) * p.x + w_.at<double>(n + 2, d) * p.y;
    for (int i = 0; i < n; ++i) {
      const double u = U(cv::norm(p - at_[i]));
      for (int d = 0; d < w_.cols; ++d) out[d] += w_.at<double>(i, d) * u;
    }
    return out;
  }

 private:
  static double U(double r) { return r > 0 ? r * r * std::log(r) : 0.0; }
  std::vector<cv::Point2d> at_;
  cv::Mat w_;
};

// A ring of points around the face where deformations fade to nothing.
std::vector<cv::Point2d> Ring() {
  std::vector<cv::Point2d> ring;
  for (int i = 0; i < 24; ++i) {
    const double a = 2 * M_PI * i / 24;
    ring.emplace_back(kCx + 0.97 * kRx * std::cos(a), kCy + 0.97 * kRy * std::sin(a));
  }
  return ring;
}

struct Model {
  int cols = 0, rows = 0;
  std::vector<cv::Point3d> neutral;               // per vertex
  std::vector<std::vector<cv::Point3d>> offsets;  // [expression][vertex]
  std::vector<bool> valid;                        // inside the ellipse
  std::vector<cv::Mat> textures;                  // per expression, BGR float
  cv::Mat mask;                                   // texels on the head
  cv::Mat eyes;                                   // 8-bit: 1, 2 inside an eye's opening
  std::array<cv::Point2d, 2> eye_centres;         // (u, v) mm: where the irises look ahead
  cv::Vec3f iris;                                 // BGR
};

// The iris and pupil radii (mm), and the soft edge they are drawn with.
constexpr double kIrisMm = 5.2, kPupilMm = 2.2, kIrisEdgeMm = 0.35;

// The eye's texel with the iris drawn `offset` mm (u, v) from where it looks ahead: drawn at
// render time, so that a gaze moves it under the lids instead of moving the lids.
cv::Vec3f WithIris(const cv::Vec3f& white, cv::Point2d uv, cv::Point2d centre, const Model& m) {
  const double d = cv::norm(uv - centre);
  auto cover = [&](double radius) {
    return float(std::clamp((radius + 0.5 * kIrisEdgeMm - d) / kIrisEdgeMm, 0.0, 1.0));
  };
  const float iris = cover(kIrisMm), pupil = cover(kPupilMm);
  const cv::Vec3f dark(0.03f, 0.03f, 0.03f);
  return (1 - iris) * white + iris * ((1 - pupil) * m.iris + pupil * dark);
}

bool IsGaze(const std::string& name) { return name == "gaze_x" || name == "gaze_y"; }

cv::Point2d GazeOf(const FaceGenerator::Weights& expression) {
  cv::Point2d gaze(0, 0);
  if (auto it = expression.find("gaze_x"); it != expression.end()) gaze.x = it->second;
  if (auto it = expression.find("gaze_y"); it != expression.end()) gaze.y = it->second;
  return gaze;
}

double Dist(cv::Point2d p, cv::Point2d a, cv::Point2d b) {
  const cv::Point2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(1e-9, ab.dot(ab)), 0.0, 1.0);
  return cv::norm(p - (a + t * ab));
}

}  // namespace

FaceGenerator::FaceGenerator(unsigned seed) : seed_(seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  identity_ = Ibug68MeanFace();
  const double width = 1 + 0.06 * u(rng), height = 1 + 0.05 * u(rng), nose = 1 + 0.1 * u(rng);
  const double eyes = 1 + 0.06 * u(rng);
  for (int k = 0; k < 68; ++k) {
    auto& p = identity_[k];
    p.x *= width;
    p.y *= height;
    if (k >= 36 && k <= 47) p.x *= eyes;
    if (k >= 27 && k <= 35) p.z *= nose;
  }
  skin_ = cv::Vec3d(0.52 + 0.12 * u(rng), 0.62 + 0.1 * u(rng), 0.80 + 0.08 * u(rng));  // BGR
  iris_hue_ = u(rng);
  noise_ = cv::Mat(256, 256, CV_32F);
  cv::RNG cvrng(seed * 31u + 7u);
  cvrng.fill(noise_, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(noise_, noise_, {0, 0}, 1.2);
}

std::vector<cv::Point3d> FaceGenerator::Landmarks(const Weights& expression) const {
  std::vector<cv::Point3d> out = identity_;
  // Jaw points lie on the surface: their depth is the surface's there.
  for (int k = 0; k <= 16; ++k) out[k].z = EllipsoidZ(out[k].x, out[k].y);
  const auto neutral = ExpressionFace("neutral");
  for (const auto& [name, w] : expression) {
    if (name == "neutral" || IsGaze(name) || w == 0) continue;
    const auto shifted = ExpressionFace(name);
    for (int k = 0; k < 68; ++k) out[k] += w * (shifted[k] - neutral[k]);
  }
  return out;
}

namespace {

// Built once per generator seed (cached: rendering many frames reuses it).
const Model& BuildModel(unsigned seed, const std::vector<cv::Point3d>& identity,
                        const cv::Vec3d& skin, double iris_hue, const cv::Mat& noise) {
  static std::map<unsigned, Model> cache;
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (auto it = cache.find(seed); it != cache.end()) return it->second;
  Model m;
  // Surface depth: the ellipsoid plus a TPS of the landmarks' depth differences (the jaw,
  // a silhouette, takes the surface's depth).
  std::vector<cv::Point2d> at;
  std::vector<std::vector<double>> dz;
  for (int k = 17; k < 68; ++k) {
    at.emplace_back(identity[k].x, identity[k].y);
    dz.push_back({identity[k].z - EllipsoidZ(identity[k].x, identity[k].y)});
  }
  for (const auto& p : Ring()) at.push_back(p), dz.push_back({0.0});
  const Tps depth(at, dz);
  // Expression displacements of every landmark (3-D), fading to zero at the ring.
  std::vector<cv::Point2d> lat;
  for (int k = 0; k < 68; ++k) lat.emplace_back(identity[k].x, identity[k].y);
  for (const auto& p : Ring()) lat.push_back(p);
  const auto neutral_face = ExpressionFace("neutral");
  std::vector<Tps> motion;
  for (int e = 0; e < kCount; ++e) {
    const auto face = ExpressionFace(kExpressions[e]);
    std::vector<std::vector<double>> d;
    for (int k = 0; k < 68; ++k) {
      const cv::Point3d v = face[k] - neutral_face[k];
      d.push_back({v.x, v.y, v.z});
    }
    for (size_t i = 0; i < Ring().size(); ++i) d.push_back({0, 0, 0});
    motion.emplace_back(lat, d);
  }
  m.cols = int(kUSize / kStep) + 1;
  m.rows = int(kVSize / kStep) + 1;
  m.offsets.assign(kCount, std::vector<cv::Point3d>(m.cols * m.rows));
  // The grid inside the ellipse, and the ring of vertices just outside it moved onto the
  // ellipse: the silhouette follows the ellipse, not the grid's staircase.
  constexpr double kEdge = 0.995;
  auto ellipse = [](double x, double y) {
    return std::pow((x - kCx) / kRx, 2) + std::pow((y - kCy) / kRy, 2);
  };
  auto inside_at = [&](int r, int c) {
    return r >= 0 && c >= 0 && r < m.rows && c < m.cols &&
           ellipse(kU0 + c * kStep, kV0 + r * kStep) < kEdge;
  };
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      double x = kU0 + c * kStep, y = kV0 + r * kStep;
      const bool inside = inside_at(r, c);
      const bool edge = !inside && (inside_at(r - 1, c) || inside_at(r + 1, c) ||
                                    inside_at(r, c - 1) || inside_at(r, c + 1));
      if (edge) {
        const double shrink = std::sqrt(kEdge / ellipse(x, y));
        x = kCx + (x - kCx) * shrink, y = kCy + (y - kCy) * shrink;
      }
      m.valid.push_back(inside || edge);
      const double z = inside ? EllipsoidZ(x, y) + depth({x, y})[0] : edge ? EllipsoidZ(x, y) : kCz;
      m.neutral.emplace_back(x, y, z);
      for (int e = 1; e < kCount; ++e) {
        const auto d = inside ? motion[e]({x, y}) : std::vector<double>{0, 0, 0};
        m.offsets[e][r * m.cols + c] = {d[0], d[1], d[2]};
      }
    }
  // Textures, painted in the neutral (x, y) parametrization.
  const cv::Size tsize(int(kUSize / kTexel), int(kVSize / kTexel));
  auto landmark = [&](int k) { return cv::Point2d(identity[k].x, identity[k].y); };
  std::vector<cv::Point> eye_l, eye_r, outer_lip, inner_lip;
  auto to_tex = [&](cv::Point2d p) {
    return cv::Point(cvRound((p.x - kU0) / kTexel), cvRound((p.y - kV0) / kTexel));
  };
  for (int k = 36; k <= 41; ++k) eye_l.push_back(to_tex(landmark(k)));
  for (int k = 42; k <= 47; ++k) eye_r.push_back(to_tex(landmark(k)));
  for (int k = 48; k <= 59; ++k) outer_lip.push_back(to_tex(landmark(k)));
  for (int k = 60; k <= 67; ++k) inner_lip.push_back(to_tex(landmark(k)));
  for (int e = 0; e < kCount; ++e) {
    cv::Mat t(tsize, CV_32FC3);
    for (int y = 0; y < tsize.height; ++y)
      for (int x = 0; x < tsize.width; ++x) {
        const double u = kU0 + x * kTexel, v = kV0 + y * kTexel;
        const float n = noise.at<float>(y % 256, x % 256);
        cv::Vec3f c = cv::Vec3f(static_cast<float>(skin[0]), static_cast<float>(skin[1]),
                                static_cast<float>(skin[2]));
        c *= 1.0f + 0.05f * n;
        // Hair: above the hairline and on the sides above the ears.
        const double hairline = -74 + 8 * std::pow(u / 60.0, 2);
        if (v < hairline || (std::abs(u) > 66 && v < -18)) {
          const float s = 0.16f + 0.05f * n;
          c = cv::Vec3f(s * 0.8f, s * 0.9f, s * 1.1f);
        }
        // Ears: a darker rim on the sides.
        const double ear = std::pow((std::abs(u) - 74) / 6.0, 2) + std::pow((v + 8) / 16.0, 2);
        if (ear < 1) c *= float(0.82 + 0.1 * ear);
        // Brows (raised brows are geometry; the texture stays).
        for (int k = 17; k < 26; ++k) {
          if (k == 21) continue;
          if (Dist({u, v}, landmark(k), landmark(k + 1)) < 2.6)
            c = cv::Vec3f(0.12f, 0.13f, 0.17f) * (1 + 0.1f * n);
        }
        // Nostrils and the nose's shadowed sides.
        for (const auto& [a, b] : {std::pair<int, int>{31, 32}, std::pair<int, int>{34, 35}}) {
          const cv::Point2d centre = (landmark(a) + landmark(b)) * 0.5 + cv::Point2d(0, -1);
          if (std::pow((u - centre.x) / 3.2, 2) + std::pow((v - centre.y) / 1.8, 2) < 1) c *= 0.25f;
        }
        // Smile creases.
        if (e == 1)
          for (int side : {-1, 1}) {
            const double d = Dist({u, v}, {side * 16.0, 14.0}, {side * 29.0, 44.0});
            if (d < 2.0) c *= float(0.72 + 0.14 * d);
          }
        t.at<cv::Vec3f>(y, x) = c;
      }
    // Lips, and the mouth's inside when open. Lips are not one flat colour: fine creases
    // run across them, with the skin's grain.
    cv::fillPoly(t, std::vector<std::vector<cv::Point>>{outer_lip}, cv::Scalar(0.30, 0.30, 0.62),
                 cv::LINE_AA);
    cv::Mat lip_mask = cv::Mat::zeros(tsize, CV_8U);
    cv::fillPoly(lip_mask, std::vector<std::vector<cv::Point>>{outer_lip}, 255);
    const cv::Rect lip_box =
        cv::boundingRect(outer_lip) & cv::Rect(0, 0, tsize.width, tsize.height);
    for (int y = lip_box.y; y < lip_box.br().y; ++y)
      for (int x = lip_box.x; x < lip_box.br().x; ++x) {
        if (!lip_mask.at<uchar>(y, x)) continue;
        const double crease = std::sin(2 * M_PI * x * kTexel / kLipCreaseMm);
        t.at<cv::Vec3f>(y, x) *= float(1 + 0.06 * noise.at<float>(y % 256, x % 256) + 0.1 * crease);
      }
    if (e == 2) {
      cv::fillPoly(t, std::vector<std::vector<cv::Point>>{inner_lip}, cv::Scalar(0.05, 0.05, 0.12),
                   cv::LINE_AA);
    } else {
      cv::polylines(t, std::vector<std::vector<cv::Point>>{inner_lip}, true,
                    cv::Scalar(0.12, 0.12, 0.30), 6, cv::LINE_AA);
    }
    // Eyes: white and the lids' lines (the iris is drawn at render time). A blink is the
    // geometry's: the upper lid's skin comes down over the opening, which closes to a line.
    for (const auto& eye : {eye_l, eye_r}) {
      cv::fillPoly(t, std::vector<std::vector<cv::Point>>{eye}, cv::Scalar(0.85, 0.88, 0.9),
                   cv::LINE_AA);
      cv::polylines(t, std::vector<std::vector<cv::Point>>{eye}, true, cv::Scalar(0.1, 0.1, 0.12),
                    5, cv::LINE_AA);
    }
    cv::GaussianBlur(t, t, {0, 0}, 1.0);
    m.textures.push_back(t);
  }
  // The irises, drawn at render time inside the openings (the lids' lines kept over them).
  m.eyes = cv::Mat::zeros(tsize, CV_8U);
  for (int e = 0; e < 2; ++e) {
    const auto& eye = e == 0 ? eye_l : eye_r;
    cv::Mat inside = cv::Mat::zeros(tsize, CV_8U);
    cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{eye}, 255);
    cv::erode(inside, inside, cv::Mat::ones(5, 5, CV_8U));  // under the lids' lines
    m.eyes.setTo(e + 1, inside);
    cv::Point2d centre(0, 0);
    for (int k = 0; k < 6; ++k) centre += landmark(36 + 6 * e + k) * (1.0 / 6);
    m.eye_centres[e] = centre;
  }
  m.iris = cv::Vec3f(float(0.25 + 0.2 * iris_hue), 0.3f, float(0.22 - 0.1 * iris_hue));
  return cache.emplace(seed, std::move(m)).first->second;
}

}  // namespace

Points FaceGenerator::Render(cv::Mat& image, const HeadAngles& pose, const Weights& expression,
                             const Camera& camera) const {
  // k x k samples a pixel. Pixel centres stay at integers: small x = (big x + 0.5) / k - 0.5;
  // nearest up and area down give the background back exactly.
  constexpr int k = 2;
  cv::Mat big;
  cv::resize(image, big, {image.cols * k, image.rows * k}, 0, 0, cv::INTER_NEAREST);
  Camera at = camera;
  at.scale *= k;
  at.centre = (camera.centre + cv::Point2d(0.5, 0.5)) * k - cv::Point2d(0.5, 0.5);
  Points points = RenderAt(big, pose, expression, at);
  cv::resize(big, image, image.size(), 0, 0, cv::INTER_AREA);
  for (auto& p : points) p = (p + cv::Point2d(0.5, 0.5)) * (1.0 / k) - cv::Point2d(0.5, 0.5);
  return points;
}

Points FaceGenerator::RenderAt(cv::Mat& image, const HeadAngles& pose, const Weights& expression,
                               const Camera& camera) const {
  const Model& m = BuildModel(seed_, identity_, skin_, iris_hue_, noise_);
  double w[kCount] = {1, 0, 0, 0, 0, 0};
  double rest = 1;
  for (int e = 1; e < kCount; ++e) {
    const auto it = expression.find(kExpressions[e]);
    w[e] = it == expression.end() ? 0.0 : it->second;
    rest -= w[e];
  }
  w[0] = rest;
  const cv::Point2d gaze = GazeOf(expression);
  const cv::Matx33d r = RotationFromAngles(pose);
  auto project = [&](const cv::Point3d& p, double* depth) {
    const cv::Vec3d c = r * cv::Vec3d(p.x, p.y, p.z);
    const double s = camera.focal_mm > 0 ? camera.scale * camera.focal_mm / (camera.focal_mm + c[2])
                                         : camera.scale;
    *depth = c[2];
    return cv::Point2d(s * c[0] + camera.centre.x, s * c[1] + camera.centre.y);
  };
  // Deformed vertices, their image positions, depths and shading.
  const int n = m.cols * m.rows;
  std::vector<cv::Point2d> screen(n);
  std::vector<double> depth(n);
  std::vector<cv::Point3d> world(n);
  for (int i = 0; i < n; ++i) {
    cv::Point3d p = m.neutral[i];
    for (int e = 1; e < kCount; ++e) p += w[e] * m.offsets[e][i];
    world[i] = p;
    screen[i] = project(p, &depth[i]);
  }
  const cv::Vec3d light =
      cv::normalize(cv::Vec3d(-0.3, -0.4, -1.0));  // toward the light, camera frame
  std::vector<float> shade(n, 1.f);
  for (int row = 0; row < m.rows; ++row)
    for (int c = 0; c < m.cols; ++c) {
      const int i = row * m.cols + c;
      const int right = row * m.cols + std::min(c + 1, m.cols - 1),
                left = row * m.cols + std::max(c - 1, 0);
      const int down = std::min(row + 1, m.rows - 1) * m.cols + c,
                up = std::max(row - 1, 0) * m.cols + c;
      const cv::Vec3d dx(world[right] - world[left]), dy(world[down] - world[up]);
      cv::Vec3d normal = cv::normalize(dy.cross(dx));
      normal = r * normal;
      if (normal[2] > 0) normal = -normal;
      shade[i] = float(0.35 + 0.65 * std::max(0.0, normal.dot(-(-light))));
    }
  // Z-buffered rasterization of the grid, texturing by interpolated (u, v).
  cv::Mat zbuf(image.size(), CV_64F, cv::Scalar(1e9));
  const int W = image.cols, H = image.rows;
  auto raster = [&](int a, int b, int c) {
    if (!m.valid[a] || !m.valid[b] || !m.valid[c]) return;
    const cv::Point2d pa = screen[a], pb = screen[b], pc = screen[c];
    const double area = (pb.x - pa.x) * (pc.y - pa.y) - (pc.x - pa.x) * (pb.y - pa.y);
    if (std::abs(area) < 1e-9) return;
    const int x0 = std::max(0, int(std::floor(std::min({pa.x, pb.x, pc.x}))));
    const int x1 = std::min(W - 1, int(std::ceil(std::max({pa.x, pb.x, pc.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({pa.y, pb.y, pc.y}))));
    const int y1 = std::min(H - 1, int(std::ceil(std::max({pa.y, pb.y, pc.y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double l1 = ((x - pa.x) * (pc.y - pa.y) - (pc.x - pa.x) * (y - pa.y)) / area;
        const double l2 = ((pb.x - pa.x) * (y - pa.y) - (x - pa.x) * (pb.y - pa.y)) / area;
        const double l0 = 1 - l1 - l2;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
        const double z = l0 * depth[a] + l1 * depth[b] + l2 * depth[c];
        double& zb = zbuf.at<double>(y, x);
        if (z >= zb) continue;
        zb = z;
        const cv::Point3d uv = l0 * m.neutral[a] + l1 * m.neutral[b] + l2 * m.neutral[c];
        const float tx = float((uv.x - kU0) / kTexel), ty = float((uv.y - kV0) / kTexel);
        const int ix = std::clamp(int(tx), 0, m.textures[0].cols - 1),
                  iy = std::clamp(int(ty), 0, m.textures[0].rows - 1);
        cv::Vec3f colour(0, 0, 0);
        const int eye = m.eyes.at<uchar>(iy, ix);
        for (int e = 0; e < kCount; ++e) {
          if (w[e] == 0) continue;
          const cv::Vec3f& texel = m.textures[e].at<cv::Vec3f>(iy, ix);
          colour += float(w[e]) *
                    (eye ? WithIris(texel, {uv.x, uv.y}, m.eye_centres[eye - 1] + gaze, m) : texel);
        }
        const float s = float(l0 * shade[a] + l1 * shade[b] + l2 * shade[c]);
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(255 * s * colour[0]),
                                              cv::saturate_cast<uchar>(255 * s * colour[1]),
                                              cv::saturate_cast<uchar>(255 * s * colour[2]));
      }
  };
  // Each grid cell as two triangles; a cell at the silhouette with one corner outside as the
  // triangle of the other three, whichever diagonal that takes: split one way only, half the
  // cells along the ellipse would lose both halves, and the outline would be a saw.
  for (int row = 0; row + 1 < m.rows; ++row)
    for (int c = 0; c + 1 < m.cols; ++c) {
      const int i = row * m.cols + c;
      const int around[4] = {i, i + 1, i + m.cols + 1, i + m.cols};  // tl, tr, br, bl
      int outside = -1, n_outside = 0;
      for (int corner = 0; corner < 4; ++corner)
        if (!m.valid[around[corner]]) outside = corner, ++n_outside;
      if (n_outside == 1)
        raster(around[(outside + 1) % 4], around[(outside + 2) % 4], around[(outside + 3) % 4]);
      else
        raster(around[0], around[1], around[3]), raster(around[1], around[2], around[3]);
    }
  // The neck: a shaded cylinder below the head, behind the chin (drawn into the z-buffer, so
  // the head covers it where it should).
  const int segments = 24;
  for (int j = 0; j < segments; ++j) {
    const double a0 = M_PI * j / segments, a1 = M_PI * (j + 1) / segments;
    const double neck_r = 42, neck_cz = kCz + 5;
    std::vector<cv::Point3d> quad = {
        {-neck_r * std::cos(a0), 60, neck_cz - neck_r * std::sin(a0)},
        {-neck_r * std::cos(a1), 60, neck_cz - neck_r * std::sin(a1)},
        {-neck_r * std::cos(a1), 220, neck_cz - neck_r * std::sin(a1)},
        {-neck_r * std::cos(a0), 220, neck_cz - neck_r * std::sin(a0)}};
    std::vector<cv::Point> poly;
    double zsum = 0;
    for (const auto& q : quad) {
      double d = 0;
      poly.emplace_back(cv::Point(project(q, &d)));
      zsum += d;
    }
    const double light_share = 0.45 + 0.45 * std::sin(0.5 * (a0 + a1));
    const cv::Vec3d colour = skin_ * (255.0 * 0.85 * light_share);
    const double z = zsum / 4 + 25;  // behind the jaw
    // The quad's coverage over its own box only (not a frame-sized layer per quad).
    const cv::Rect box = cv::boundingRect(poly) & cv::Rect(0, 0, W, H);
    if (box.empty()) continue;
    cv::Mat layer = cv::Mat::zeros(box.size(), CV_8U);
    for (auto& q : poly) q -= box.tl();
    cv::fillConvexPoly(layer, poly, 255);
    for (int y = box.y; y < box.y + box.height; ++y)
      for (int x = box.x; x < box.x + box.width; ++x)
        if (layer.at<uchar>(y - box.y, x - box.x) && z < zbuf.at<double>(y, x)) {
          zbuf.at<double>(y, x) = z;
          image.at<cv::Vec3b>(y, x) =
              cv::Vec3b(cv::saturate_cast<uchar>(colour[0]), cv::saturate_cast<uchar>(colour[1]),
                        cv::saturate_cast<uchar>(colour[2]));
        }
  }
  Points points;
  double unused = 0;
  for (const auto& p : Landmarks(expression)) points.push_back(project(p, &unused));
  return points;
}

void RenderBystander(cv::Mat& frame, const Camera& camera) {
  static const FaceGenerator bystander(3);
  bystander.Render(frame, {-10, 0, 0}, {{"neutral", 1.0}}, camera);
}

}  // namespace retarget::testing
