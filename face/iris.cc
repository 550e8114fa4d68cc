#include "face/iris.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace retarget {
namespace {

// The crop: the eye's corners this many px apart, the crop wider and taller by these shares.
constexpr double kEyePx = 40;
constexpr double kCropWide = 1.3, kCropTall = 0.8;
// Eyes narrower than this in the image hold too few pixels to find an iris in.
constexpr double kMinEyePx = 8;
// Openness below which the lids cover the iris (a blink), and above which it shows whole.
constexpr double kShut = 0.1, kOpen = 0.18;
// The iris's radius lies in this range of the eye's width, most often near the middle: the
// iris is about 12 mm across in every adult, the eye's opening about 28-32 mm wide.
constexpr double kMinRadius = 0.15, kMaxRadius = 0.28, kTypicalRadius = 0.21;
// The darkness of the iris against the white beside it (0..1): below the first, nothing
// stands out (skin of a shut lid, a track off the eye); from the second on, plain.
constexpr double kFaintContrast = 0.04, kPlainContrast = 0.12;

struct EyeFrame {
  cv::Point2d origin, along, across;  // the first corner; unit vectors along and across
  double width = 0;
};

EyeFrame FrameOf(const Points& c) {
  EyeFrame f;
  f.origin = c[0];
  const cv::Point2d axis = c[3] - c[0];
  f.width = cv::norm(axis);
  f.along = f.width > 0 ? axis * (1.0 / f.width) : cv::Point2d(1, 0);
  f.across = {-f.along.y, f.along.x};
  return f;
}

// The crop's pixel -> the image, and the contour in the crop.
struct Crop {
  cv::Mat gray;  // 8-bit
  cv::Mat mask;  // inside the lids
  cv::Matx23d to_image;
  Points contour;
};

Crop CropEye(const cv::Mat& gray, const Points& contour, const EyeFrame& f) {
  Crop crop;
  const double s = kEyePx / f.width;
  const cv::Size size(int(std::lround(kEyePx * kCropWide)), int(std::lround(kEyePx * kCropTall)));
  // The crop's centre on the middle of the corners' line, moved across to the lids' middle.
  double middle = 0;
  for (const auto& p : contour) middle += (p - f.origin).dot(f.across) / double(contour.size());
  const cv::Point2d centre = 0.5 * (contour[0] + contour[3]) + middle * f.across;
  const cv::Point2d a = f.along * (1 / s), b = f.across * (1 / s);
  const cv::Point2d o = centre - a * (0.5 * size.width) - b * (0.5 * size.height);
  crop.to_image = {a.x, b.x, o.x, a.y, b.y, o.y};
  cv::warpAffine(gray, crop.gray, cv::Mat(crop.to_image), size,
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  std::vector<cv::Point> poly;
  constexpr int kShift = 4;
  for (const auto& p : contour) {
    const cv::Point2d d = p - o;
    const cv::Point2d q(d.dot(f.along) * s, d.dot(f.across) * s);
    crop.contour.push_back(q);
    poly.emplace_back(int(std::lround(q.x * (1 << kShift))), int(std::lround(q.y * (1 << kShift))));
  }
  crop.mask = cv::Mat::zeros(size, CV_8U);
  cv::fillPoly(crop.mask, std::vector<std::vector<cv::Point>>{poly}, 255, cv::LINE_8, kShift);
  return crop;
}

// Timm and Barth's objective over the candidates in `mask`: the mean squared alignment of
// the directions to the strong gradients with those gradients, times the darkness there.
cv::Mat CentreObjective(const cv::Mat& gray, const cv::Mat& mask) {
  cv::Mat smooth, gx, gy;
  cv::GaussianBlur(gray, smooth, {0, 0}, 0.8);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::Mat magnitude;
  cv::magnitude(gx, gy, magnitude);
  // Gradients from inside the lids only (eroded: not their edges).
  cv::Mat inner;
  cv::erode(mask, inner, cv::Mat::ones(3, 3, CV_8U));
  cv::Scalar mean, spread;
  cv::meanStdDev(magnitude, mean, spread, inner);
  const float threshold = float(mean[0] + 0.3 * spread[0]);
  struct Edge {
    float x, y, dx, dy;
  };
  std::vector<Edge> edges;
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x) {
      const float m = magnitude.at<float>(y, x);
      if (!inner.at<uchar>(y, x) || m <= threshold || m <= 0) continue;
      edges.push_back({float(x), float(y), gx.at<float>(y, x) / m, gy.at<float>(y, x) / m});
    }
  cv::Mat objective = cv::Mat::zeros(gray.size(), CV_32F);
  if (edges.empty()) return objective;
  cv::Mat dark;
  cv::GaussianBlur(gray, dark, {0, 0}, 2.0);
  auto at = [&](int x, int y) {
    float sum = 0;
    for (const Edge& e : edges) {
      const float dx = e.x - float(x), dy = e.y - float(y);
      const float along = dx * e.dx + dy * e.dy, d2 = dx * dx + dy * dy;
      if (along > 0) sum += along * along / d2;  // the squared cosine
    }
    return sum / float(edges.size()) * float(255 - dark.at<uchar>(y, x));
  };
  // Every other pixel first, then every pixel around the best (the objective is smooth at
  // this scale: a quarter of the cost).
  constexpr int kCoarse = 2, kAround = 2;
  cv::Point best(-1, -1);
  float top = -1;
  for (int y = 0; y < gray.rows; y += kCoarse)
    for (int x = 0; x < gray.cols; x += kCoarse)
      if (mask.at<uchar>(y, x)) {
        const float v = objective.at<float>(y, x) = at(x, y);
        if (v > top) top = v, best = {x, y};
      }
  if (best.x < 0) return objective;
  for (int y = std::max(0, best.y - kAround); y <= std::min(gray.rows - 1, best.y + kAround); ++y)
    for (int x = std::max(0, best.x - kAround); x <= std::min(gray.cols - 1, best.x + kAround); ++x)
      if (mask.at<uchar>(y, x)) objective.at<float>(y, x) = at(x, y);
  return objective;
}

// The peak of `objective`, to a fraction of a pixel (a parabola through its neighbours).
cv::Point2d Peak(const cv::Mat& objective) {
  cv::Point best;
  double top = 0;
  cv::minMaxLoc(objective, nullptr, &top, nullptr, &best);
  cv::Point2d p(best);
  if (top <= 0) return {NAN, NAN};
  auto offset = [](float a, float b, float c) {
    const float den = a - 2 * b + c;
    return den < 0 ? std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f) : 0.f;
  };
  const int x = best.x, y = best.y;
  if (x > 0 && x + 1 < objective.cols)
    p.x += offset(objective.at<float>(y, x - 1), objective.at<float>(y, x),
                  objective.at<float>(y, x + 1));
  if (y > 0 && y + 1 < objective.rows)
    p.y += offset(objective.at<float>(y - 1, x), objective.at<float>(y, x),
                  objective.at<float>(y + 1, x));
  return p;
}

float Sample(const cv::Mat& m, cv::Point2d p) {
  const int x = int(std::floor(p.x)), y = int(std::floor(p.y));
  if (x < 0 || y < 0 || x + 1 >= m.cols || y + 1 >= m.rows) return 0;
  const float fx = float(p.x - x), fy = float(p.y - y);
  return (1 - fy) * ((1 - fx) * m.at<float>(y, x) + fx * m.at<float>(y, x + 1)) +
         fy * ((1 - fx) * m.at<float>(y + 1, x) + fx * m.at<float>(y + 1, x + 1));
}

// The radius (crop px) where the outward gradient along the near-horizontal rays peaks.
double RadiusAt(const cv::Mat& gray, const cv::Mat& mask, cv::Point2d centre) {
  cv::Mat smooth, gx, gy;
  cv::GaussianBlur(gray, smooth, {0, 0}, 1.0);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  double best = 0, best_r = kTypicalRadius * kEyePx;
  for (double r = kMinRadius * kEyePx; r <= kMaxRadius * kEyePx; r += 0.5) {
    double sum = 0;
    int n = 0;
    for (int side : {0, 1})
      for (int deg = -35; deg <= 35; deg += 5) {
        const double a = (deg + 180.0 * side) * M_PI / 180;
        const cv::Point2d dir(std::cos(a), std::sin(a));
        const cv::Point2d at = centre + r * dir;
        const int x = int(std::lround(at.x)), y = int(std::lround(at.y));
        if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows || !mask.at<uchar>(y, x)) continue;
        sum += Sample(gx, at) * dir.x + Sample(gy, at) * dir.y, ++n;
      }
    // The edge's strength, less where the radius is unusual (the pupil's edge, a lid's).
    const double unusual = (r / kEyePx - kTypicalRadius) / 0.05;
    const double score = sum / std::max(n, 1) * std::exp(-0.5 * unusual * unusual);
    if (n >= 4 && score > best) best = score, best_r = r;
  }
  return best_r;
}

// How much darker the disc is than the white beside it, 0..1: the brighter of the opening's
// two sides level with the disc (looking far aside, one side is a sliver). An iris is a dark
// disc in a light band; a shut lid's lashes or a brow inside a track that missed the blink
// are a dark band, as dark beside the disc as in it.
double Contrast(const cv::Mat& gray, const cv::Mat& mask, cv::Point2d centre, double radius) {
  double in = 0, side[2] = {0, 0};
  int n_in = 0, n_side[2] = {0, 0};
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      const cv::Point2d d = cv::Point2d(x, y) - centre;
      const double v = gray.at<uchar>(y, x);
      if (cv::norm(d) < 0.8 * radius) in += v, ++n_in;
      if (std::abs(d.y) < 0.6 * radius && std::abs(d.x) > 1.25 * radius) {
        const int s = d.x > 0;
        side[s] += v, ++n_side[s];
      }
    }
  if (n_in < 3) return 0;
  double brightest = -1;
  for (int s : {0, 1})
    if (n_side[s] >= 3) brightest = std::max(brightest, side[s] / n_side[s]);
  if (brightest < 0) return 0;
  return std::max(0.0, (brightest - in / n_in) / 255.0);
}

double Ramp(double v, double lo, double hi) { return std::clamp((v - lo) / (hi - lo), 0.0, 1.0); }

}  // namespace

double EyeOpenness(const Points& c) {
  const double width = cv::norm(c[3] - c[0]);
  if (!(width > 0)) return 0;
  return 0.5 * (cv::norm(c[5] - c[1]) + cv::norm(c[4] - c[2])) / width;
}

Iris LocateIris(const cv::Mat& gray, const Points& contour) {
  Iris iris;
  if (gray.empty() || gray.type() != CV_8UC1 || contour.size() != 6 || CountKnown(contour) != 6)
    return iris;
  const EyeFrame f = FrameOf(contour);
  const double open = Ramp(EyeOpenness(contour), kShut, kOpen);
  if (f.width < kMinEyePx || open <= 0) return iris;
  const Crop crop = CropEye(gray, contour, f);
  if (cv::countNonZero(crop.mask) < 20) return iris;
  const cv::Point2d centre = Peak(CentreObjective(crop.gray, crop.mask));
  if (!IsKnown(centre)) return iris;
  const double radius = RadiusAt(crop.gray, crop.mask, centre);
  const double contrast = Contrast(crop.gray, crop.mask, centre, radius);
  const cv::Matx23d& m = crop.to_image;
  iris.centre = {m(0, 0) * centre.x + m(0, 1) * centre.y + m(0, 2),
                 m(1, 0) * centre.x + m(1, 1) * centre.y + m(1, 2)};
  iris.radius = radius * f.width / kEyePx;
  iris.confidence = open * Ramp(contrast, kFaintContrast, kPlainContrast);
  return iris;
}

cv::Point2d GazeInEye(const cv::Point2d& point, const Points& contour) {
  const EyeFrame f = FrameOf(contour);
  if (!(f.width > 0) || !IsKnown(point)) return {NAN, NAN};
  const cv::Point2d d = point - f.origin;
  return {d.dot(f.along) / f.width, d.dot(f.across) / f.width};
}

cv::Point2d PointInEye(const cv::Point2d& gaze, const Points& contour) {
  const EyeFrame f = FrameOf(contour);
  return f.origin + f.width * (gaze.x * f.along + gaze.y * f.across);
}

}  // namespace retarget

namespace retarget {

std::optional<cv::Point2d> FaceGaze(const std::array<Iris, 2>& irises, const Points& points,
                                    const FaceLayout& layout, double* confidence) {
  if (!layout.has_features()) return std::nullopt;
  cv::Point2d sum(0, 0);
  double weight = 0, best = 0;
  for (int e = 0; e < 2; ++e) {
    if (!irises[e].found()) continue;
    const Points eye = PickPoints(points, layout.eyes[e]);
    if (CountKnown(eye) != 6) continue;
    sum += irises[e].confidence * GazeInEye(irises[e].centre, eye);
    weight += irises[e].confidence;
    best = std::max(best, irises[e].confidence);
  }
  if (confidence) *confidence = best;
  if (weight <= 0) return std::nullopt;
  return sum * (1.0 / weight);
}

namespace {

// Eye `e`'s openness over its rest's; NaN where either is unknown.
double OpennessShare(const Points& points, const FaceLayout& layout, int e, double rest) {
  const Points eye = PickPoints(points, layout.eyes[e]);
  if (CountKnown(eye) != 6 || !(rest > 0)) return NAN;
  return EyeOpenness(eye) / rest;
}

}  // namespace

Points WithShutEyesClosed(const Points& points, const std::array<Iris, 2>& irises,
                          const FaceLayout& layout, const std::array<double, 2>& rest_openness,
                          const std::array<double, 2>& reliability) {
  Points out = points;
  if (!layout.has_features()) return out;
  // How surely each eye's iris is hidden: its absence, as far as the eye's iris is found
  // while open (an unreliable eye's says nothing: it reads hidden).
  std::array<double, 2> hidden{};
  for (int e = 0; e < 2; ++e)
    hidden[e] = 1 - std::clamp(reliability[e], 0.0, 1.0) *
                        Ramp(irises[e].found() ? irises[e].confidence : 0, 0, kSeenIris);
  for (int e = 0; e < 2; ++e) {
    const double share = OpennessShare(points, layout, e, rest_openness[e]);
    if (std::isnan(share)) continue;
    const double closing = Ramp(kClosingFrom - share, 0, kClosingFrom - kClosingAt);
    // Eyes blink together: an iris missed in one eye while the other's shows is the finder's
    // miss (a squint, glare on glasses), not a wink, which would flicker from frame to frame.
    const double both_hidden = std::min(hidden[e], hidden[1 - e]);
    const double shut = closing * both_hidden * std::clamp(reliability[e], 0.0, 1.0);
    if (shut <= 0) continue;
    for (int i = 0; i < 2; ++i) {
      const int upper = layout.upper_lids[e][i], lower = layout.lower_lids[e][i];
      out[upper] += shut * (points[lower] - points[upper]);
    }
  }
  return out;
}

Points WithLidsClosingTogether(const Points& points, const FaceLayout& layout,
                               const std::array<double, 2>& rest_openness) {
  Points out = points;
  if (!layout.has_features()) return out;
  for (int e = 0; e < 2; ++e) {
    const Points eye = PickPoints(points, layout.eyes[e]);
    const double width = CountKnown(eye) == 6 ? cv::norm(eye[3] - eye[0]) : NAN;
    if (!(width > 0) || !(rest_openness[e] > 0)) continue;
    std::array<double, 2> gap{};
    for (int i = 0; i < 2; ++i)
      gap[i] = cv::norm(points[layout.lower_lids[e][i]] - points[layout.upper_lids[e][i]]);
    const double least = std::min(gap[0], gap[1]);
    const double together =
        Ramp(1 - least / (rest_openness[e] * width), kTogetherFrom, kTogetherAt);
    if (together <= 0) continue;
    for (int i = 0; i < 2; ++i) {
      if (!(gap[i] > least)) continue;
      const int upper = layout.upper_lids[e][i], lower = layout.lower_lids[e][i];
      out[upper] += together * (1 - least / gap[i]) * (points[lower] - points[upper]);
    }
  }
  return out;
}

void IrisReliability::Add(const Points& points, const std::array<Iris, 2>& irises,
                          const FaceLayout& layout, const std::array<double, 2>& rest_openness) {
  if (!layout.has_features()) return;
  for (int e = 0; e < 2; ++e) {
    // Open (NaN, unknown, is not).
    if (!(OpennessShare(points, layout, e, rest_openness[e]) >= kOpenShare)) continue;
    ++open_[e];
    seen_[e] += irises[e].found() && irises[e].confidence >= kSeenIris;
  }
}

std::array<double, 2> IrisReliability::Of() const {
  std::array<double, 2> out{0, 0};
  for (int e = 0; e < 2; ++e)
    if (open_[e] >= kOpenFramesToJudge)
      out[e] = Ramp(double(seen_[e]) / open_[e], kUnreliableShare, kReliableShare);
  return out;
}

}  // namespace retarget
