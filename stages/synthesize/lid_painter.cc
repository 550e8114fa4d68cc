#include "stages/synthesize/lid_painter.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace retarget {
namespace {

// The lash band's height is looked for up to this share of the eye's width above the lid.
constexpr double kLashSearch = 0.35, kMinLash = 0.04, kMaxLash = 0.25;
// The lashes' top where the grey has risen this share of the way from the darkest to the skin.
constexpr double kLashRise = 0.6;
// The skin strip's top: this share of the way from the lashes' top to the brow's line as
// drawn; it is drawn whole up to kSkinWhole of its height, then fades out (the mesh's
// stretched band, lashes included, lies under its lower part). Its texture: the skin under
// the lower lid from these shares of the eye's width below it (past the lower lashes).
constexpr double kSkinTop = 0.6, kSkinWhole = 0.7;
constexpr double kUnderEye[3] = {0.12, 0.24, 0.34};
// The strips are drawn from this share of the eye's opening closed, wholly from the second.
constexpr double kLidsFrom = 0.1, kLidsWhole = 0.4;

double Ramp(double v, double lo, double hi) { return std::clamp((v - lo) / (hi - lo), 0.0, 1.0); }

// A point of a polyline at parameter t (0 at its first point, 1 at the next, ...).
cv::Point2d Along(const Points& line, double t) {
  const int i = std::clamp(static_cast<int>(std::floor(t)), 0, static_cast<int>(line.size()) - 2);
  const double f = t - i;
  return line[i] + f * (line[i + 1] - line[i]);
}

// The eye's "up": perpendicular to the corners' line, toward the brow.
cv::Point2d Up(const Points& contour, const Points& brow) {
  const cv::Point2d axis = contour[3] - contour[0];
  cv::Point2d up(axis.y, -axis.x);
  up *= 1.0 / std::max(1e-9, cv::norm(up));
  const cv::Point2d to_brow = Along(brow, 2.0) - 0.5 * (contour[0] + contour[3]);
  return up.dot(to_brow) >= 0 ? up : -up;
}

float GreyAt(const cv::Mat& gray, cv::Point2d p) {
  cv::Mat patch;
  cv::getRectSubPix(gray, {1, 1}, cv::Point2f(p), patch, CV_32F);
  return patch.at<float>(0, 0);
}

// The lash band's height above one lid point, over the eye's width; NaN where no dark band
// gives way to lighter skin.
double LashAbove(const cv::Mat& gray, cv::Point2d lid, cv::Point2d up, double width) {
  constexpr int kSteps = 35;
  std::vector<float> g;
  for (int s = 0; s <= kSteps; ++s)
    g.push_back(GreyAt(gray, lid + up * (kLashSearch * width * s / kSteps)));
  const int darkest =
      static_cast<int>(std::min_element(g.begin(), g.begin() + kSteps / 2) - g.begin());
  const float skin = *std::max_element(g.begin() + darkest, g.end());
  if (skin - g[darkest] < 15) return NAN;  // nothing stands out
  const float level = g[darkest] + float(kLashRise) * (skin - g[darkest]);
  for (int s = darkest; s <= kSteps; ++s)
    if (g[s] >= level) return kLashSearch * s / kSteps;
  return NAN;
}

}  // namespace

double LashShare(const cv::Mat& gray, const Points& contour, const Points& brow) {
  const double width = cv::norm(contour[3] - contour[0]);
  if (gray.empty() || !(width > 0)) return kDefaultLashShare;
  const cv::Point2d up = Up(contour, brow);
  double sum = 0;
  int n = 0;
  for (int i : {1, 2})
    if (const double h = LashAbove(gray, contour[i], up, width); std::isfinite(h)) sum += h, ++n;
  return n ? std::clamp(sum / n, kMinLash, kMaxLash) : kDefaultLashShare;
}

namespace {

Points EyeOf(const Points& face, const FaceLayout& l, int e) { return PickPoints(face, l.eyes[e]); }
Points BrowOf(const Points& face, const FaceLayout& l, int e) {
  return Points(face.begin() + l.brows[5 * e], face.begin() + l.brows[5 * e] + 5);
}

// Per eye 5 rows of 6 points (beyond the corner, corner, lid, lid, corner, beyond): the lid,
// the lashes' top, the skin's start (drawn at the lashes' top), the skin drawn whole, the
// skin's top (faded out). The columns beyond the corners, faded out, cover the mesh's
// stretched lashes there too and soften the strips' sides.
constexpr int kColumns = 6, kRows = 5, kPerEye = kColumns * kRows;
constexpr double kBeyondCorner = 0.3;  // of the eye's width, along its axis

// A row's columns beyond the eye's corners, and a column's share of the lash band's height.
Points Widened(const Points& four, const Points& eye) {
  const cv::Point2d out = (eye[0] - eye[3]) * kBeyondCorner;
  return {four[0] + out, four[0], four[1], four[2], four[3], four[3] - out};
}
double ColumnHeight(int i) {
  return i == 0 || i == kColumns - 1 ? 0.2 : i == 1 || i == 4 ? 0.5 : 1.0;
}

std::vector<Triangle> StripTriangles() {
  std::vector<Triangle> out;
  for (int e = 0; e < 2; ++e)
    for (int row = 0; row + 1 < kRows; ++row) {
      const int a = kPerEye * e + kColumns * row, b = a + kColumns;
      for (int i = 0; i + 1 < kColumns; ++i) {
        out.emplace_back(a + i, a + i + 1, b + i + 1);
        out.emplace_back(a + i, b + i + 1, b + i);
      }
    }
  return out;
}

// An eye as the strips see it: its points, its brow's, its "up", its width, and its lid's row
// with the lashes' top above it.
struct EyeRows {
  Points eye, brow;
  cv::Point2d up;
  double width = 0;
  Points lid, lashes;
};

EyeRows EyeRowsOf(const Points& face, const FaceLayout& layout, int e, double lash_share) {
  EyeRows r;
  r.eye = EyeOf(face, layout, e);
  r.brow = BrowOf(face, layout, e);
  r.up = Up(r.eye, r.brow);
  r.width = cv::norm(r.eye[3] - r.eye[0]);
  r.lid = Widened({r.eye[0], r.eye[1], r.eye[2], r.eye[3]}, r.eye);
  // Thinner toward the corners, where the lid's edge runs into them.
  for (int i = 0; i < kColumns; ++i)
    r.lashes.push_back(r.lid[i] + lash_share * r.width * ColumnHeight(i) * r.up);
  return r;
}

void Append(Points* out, const std::vector<Points>& rows) {
  for (const Points& row : rows) out->insert(out->end(), row.begin(), row.end());
}

}  // namespace

Points LidPainter::StripPoints(const Points& face, const std::array<double, 2>& lash_share) const {
  Points out;
  for (int e = 0; e < 2; ++e) {
    const EyeRows r = EyeRowsOf(face, layout_, e, lash_share[e]);
    Points whole, top;
    for (int i = 0; i < kColumns; ++i) {
      const cv::Point2d b = Along(r.brow, 4.0 * i / (kColumns - 1));
      // The skin's top above the lashes' whatever the brow does (a frown lowers it).
      const double rise = std::max((b - r.lashes[i]).dot(r.up) * kSkinTop, 0.05 * r.width);
      whole.push_back(r.lashes[i] + kSkinWhole * rise * r.up);
      top.push_back(r.lashes[i] + rise * r.up);
    }
    // The skin strip starts at the lashes' top (a row of its own: its source lies elsewhere).
    Append(&out, {r.lid, r.lashes, r.lashes, whole, top});
  }
  return out;
}

Points LidPainter::SourcePoints(const Points& photo,
                                const std::array<double, 2>& lash_share) const {
  Points out;
  for (int e = 0; e < 2; ++e) {
    const EyeRows r = EyeRowsOf(photo, layout_, e, lash_share[e]);
    // The skin under the lower lid, past its lashes, mirrored: the open eye's own lid skin
    // lies folded under the brow, often too thin to stretch (a low brow meets the lashes).
    const Points lower = Widened({r.eye[0], r.eye[5], r.eye[4], r.eye[3]}, r.eye);
    std::vector<Points> below(3);
    for (int row = 0; row < 3; ++row)
      for (int i = 0; i < kColumns; ++i)
        below[row].push_back(lower[i] -
                             r.up * (r.width * kUnderEye[row] * std::max(0.5, ColumnHeight(i))));
    Append(&out, {r.lid, r.lashes, below[0], below[1], below[2]});
  }
  return out;
}

LidPainter::LidPainter(const std::vector<TexturePhoto>& photos, const FaceLayout& layout)
    : layout_(layout) {
  std::vector<TexturePhoto> strips;
  for (const TexturePhoto& p : photos) {
    cv::Mat gray;
    cv::cvtColor(p.image, gray, cv::COLOR_BGR2GRAY);
    std::array<double, 2> share{};
    for (int e = 0; e < 2; ++e)
      share[e] = LashShare(gray, EyeOf(p.points, layout_, e), BrowOf(p.points, layout_, e));
    lash_share_.push_back(share);
    strips.push_back({p.image, SourcePoints(p.points, share)});
  }
  mapper_ = std::make_unique<TextureMapper>(std::move(strips), StripTriangles());
}

void LidPainter::Paint(SynthesizedFace* face, const Points& drawn, const Points& rest,
                       const std::vector<BlendSource>& sources, cv::Size canvas) const {
  if (face->roi.empty() || sources.empty() || rest.empty()) return;
  std::array<double, 2> closed{}, share{};
  for (int e = 0; e < 2; ++e) {
    const double at_rest = EyeOpening(rest, layout_, e);
    closed[e] = at_rest > 0
                    ? Ramp(1 - EyeOpening(drawn, layout_, e) / at_rest, kLidsFrom, kLidsWhole)
                    : 0.0;
    for (const BlendSource& s : sources) share[e] += s.weight * lash_share_[s.photo][e];
  }
  if (closed[0] <= 0 && closed[1] <= 0) return;
  FaceRequest request(StripPoints(drawn, share), {}, sources, canvas, false);
  request.point_alpha.assign(2 * kPerEye, 0.f);
  for (int e = 0; e < 2; ++e)
    for (int row = 0; row + 1 < kRows; ++row)
      for (int i = 1; i + 1 < kColumns; ++i)
        request.point_alpha[kPerEye * e + kColumns * row + i] = float(closed[e]);
  const SynthesizedFace lids = mapper_->Synthesize(request);
  const cv::Rect both = lids.roi & face->roi;
  if (both.empty()) return;
  cv::Mat into = face->bgr(both - face->roi.tl());
  const cv::Mat from = lids.bgr(both - lids.roi.tl()), alpha = lids.mask(both - lids.roi.tl());
  for (int y = 0; y < both.height; ++y)
    for (int x = 0; x < both.width; ++x) {
      const float a = alpha.at<uchar>(y, x) / 255.f;
      if (a <= 0) continue;
      cv::Vec3b& d = into.at<cv::Vec3b>(y, x);
      const cv::Vec3b& s = from.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) d[c] = cv::saturate_cast<uchar>(d[c] + a * (s[c] - d[c]));
    }
}

}  // namespace retarget
