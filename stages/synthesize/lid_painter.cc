#include "stages/synthesize/lid_painter.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "base/statistics.h"

namespace retarget {
namespace {

// The lash band's height is looked for up to this share of the eye's width above the lid.
constexpr double kLashSearch = 0.35, kMinLash = 0.04, kMaxLash = 0.25;
// The lashes' top where the grey has risen this share of the way from the darkest to the skin.
constexpr double kLashRise = 0.6;
// The skin strip's top: this share of the way from the lashes' top to the brow's line as
// drawn; it is drawn whole up to kSkinWhole of its height, then fades out (the mesh's
// stretched band, lashes included, lies under it).
constexpr double kSkinTop = 0.8, kSkinWhole = 0.7;
// The lashes' dark: this share of the way up the lash band's greys (0: the darkest).
constexpr double kLashGrey = 0.15;
// The skin under the lower lid is read from these shares of the eye's width below it (past
// the lower lashes), as its middle grey.
constexpr double kUnderFrom = 0.12, kUnderTo = 0.34;
// How far in from each side (a share of the strip's length) the colours drawn beyond the
// corners reach into the skin.
constexpr double kSidesReach = 0.4;
// Across the lash strip, from the lid up: wholly the lashes' dark, then to skin.
constexpr double kLashDarkTo = 0.4;
// The strips are drawn from this share of the eye's opening closed, wholly from the second.
constexpr double kLidsFrom = 0.1, kLidsWhole = 0.4;
// The lid's line becomes an even arc from this share closed, wholly from the second.
constexpr double kShutFrom = 0.5, kShutAt = 0.85;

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

// Per eye 4 rows of kColumns points: the lid, the lashes' top, the skin drawn whole, the
// skin's top (faded out). Along a row: a column beyond the corner, the corner, the lid's
// curve between the corners, the other corner, a column beyond it. The columns beyond the
// corners, faded out (the strips are whole from the corners in), cover the mesh's stretched
// lashes there too and soften the strips' sides; the curve's columns follow a spline through the
// lid's points, so that a shut lid is an arc, not a polyline bent at its two points.
constexpr int kPerSpan = 3;  // columns per span of the lid's 3 (corner to point to ...)
constexpr int kColumns = 3 * kPerSpan + 3, kRows = 4, kPerEye = kColumns * kRows;
constexpr double kBeyondCorner = 0.5;  // of the eye's width, along its axis
// How opaque each row is: whole along the lid and the lashes, fading out toward the brow all
// the way up the skin, so that the skin's top shows no line.
constexpr double kRowAlpha[] = {1.0, 1.0, 0.85, 0.0};

// A Catmull-Rom spline through `p` (ends mirrored), at t in [0, p.size() - 1].
cv::Point2d Spline(const Points& p, double t) {
  const int n = static_cast<int>(p.size());
  const int i = std::clamp(static_cast<int>(std::floor(t)), 0, n - 2);
  const double f = t - i;
  auto at = [&](int k) {
    return k < 0 ? 2 * p[0] - p[1] : k >= n ? 2 * p[n - 1] - p[n - 2] : p[k];
  };
  const cv::Point2d a = at(i - 1), b = at(i), c = at(i + 1), d = at(i + 2);
  return 0.5 * (2 * b + (c - a) * f + (2 * a - 5 * b + 4 * c - d) * f * f +
                (3 * b - a - 3 * c + d) * f * f * f);
}

// A row along a lid (`four`: corner, lid, lid, corner) with the columns beyond the corners.
Points LidRow(const Points& four, const Points& eye) {
  const cv::Point2d out = (eye[0] - eye[3]) * kBeyondCorner;
  Points row{four[0] + out};
  for (int i = 0; i <= 3 * kPerSpan; ++i) row.push_back(Spline(four, double(i) / kPerSpan));
  row.push_back(four[3] - out);
  return row;
}

// Where a column lies along the eye, 0 at a corner and 1 in the middle, and its share of the
// lash band's height: a fifth beyond the corners, thinning toward them.
double AlongEye(int i) {
  return std::sin(M_PI * std::clamp(double(i - 1) / (kColumns - 3), 0.0, 1.0));
}
double ColumnHeight(int i) {
  return i == 0 || i == kColumns - 1 ? 0.2 : 0.5 + 0.5 * std::sqrt(AlongEye(i));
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

// The lid's row shaped, by `shut` (0..1), as an even arc from corner to corner that sags as
// far as the lid's points do on average: a shut lid lies along the lower one in one curve,
// where its points, each a few px off, would bend the lash line into an S.
Points ShutShape(const Points& upper, double shut) {
  if (shut <= 0) return upper;
  const cv::Point2d from = upper[1], to = upper[kColumns - 2];
  auto chord = [&](int i) { return from + (to - from) * (double(i - 1) / (kColumns - 3)); };
  cv::Point2d sag(0, 0);
  double along = 0;
  for (int i = 1; i + 1 < kColumns; ++i) sag += upper[i] - chord(i), along += AlongEye(i);
  sag *= 1.0 / std::max(along, 1e-9);
  Points out = upper;
  for (int i = 0; i < kColumns; ++i) out[i] += shut * (chord(i) + AlongEye(i) * sag - upper[i]);
  return out;
}

EyeRows EyeRowsOf(const Points& face, const FaceLayout& layout, int e, double lash_share,
                  double shut = 0) {
  EyeRows r;
  r.eye = EyeOf(face, layout, e);
  r.brow = BrowOf(face, layout, e);
  r.up = Up(r.eye, r.brow);
  r.width = cv::norm(r.eye[3] - r.eye[0]);
  r.lid = ShutShape(LidRow({r.eye[0], r.eye[1], r.eye[2], r.eye[3]}, r.eye), shut);
  // Thinner toward the corners, where the lid's edge runs into them.
  for (int i = 0; i < kColumns; ++i)
    r.lashes.push_back(r.lid[i] + lash_share * r.width * ColumnHeight(i) * r.up);
  return r;
}

// The brow's line at a strip column.
cv::Point2d BrowAt(const EyeRows& r, int i) { return Along(r.brow, 4.0 * i / (kColumns - 1)); }

void Append(Points* out, const std::vector<Points>& rows) {
  for (const Points& row : rows) out->insert(out->end(), row.begin(), row.end());
}

cv::Vec3f ColourAt(const cv::Mat& bgr, cv::Point2d p) {
  cv::Mat patch;
  cv::getRectSubPix(bgr, {1, 1}, cv::Point2f(p), patch, CV_32FC3);
  return patch.at<cv::Vec3f>(0, 0);
}

// The colour at `share` of `samples` ordered by grey (0: the darkest).
cv::Vec3f ByGrey(std::vector<cv::Vec3f> samples, double share) {
  if (samples.empty()) return {0, 0, 0};
  auto grey = [](const cv::Vec3f& c) { return 0.114f * c[0] + 0.587f * c[1] + 0.299f * c[2]; };
  const auto at = samples.begin() + static_cast<long>(share * double(samples.size() - 1) + 0.5);
  std::nth_element(samples.begin(), at, samples.end(),
                   [&](const cv::Vec3f& a, const cv::Vec3f& b) { return grey(a) < grey(b); });
  return *at;
}

// The colours along a segment, kSamples of them, appended to `samples`.
constexpr int kSamples = 9;
void AppendSamples(const cv::Mat& bgr, cv::Point2d from, cv::Point2d to,
                   std::vector<cv::Vec3f>* samples) {
  for (int s = 0; s < kSamples; ++s)
    samples->push_back(ColourAt(bgr, from + (to - from) * (s / (kSamples - 1.0))));
}

// The colour at `share` by grey of what lies along a segment.
cv::Vec3f AlongSegment(const cv::Mat& bgr, cv::Point2d from, cv::Point2d to, double share) {
  std::vector<cv::Vec3f> samples;
  AppendSamples(bgr, from, to, &samples);
  return ByGrey(std::move(samples), share);
}

// A photo's lashes' dark: the darker end of what lies across its upper lid's lash band.
cv::Vec3f LashColourOf(const cv::Mat& bgr, const EyeRows& r) {
  std::vector<cv::Vec3f> lashes;
  for (int i = 1; i + 1 < kColumns; ++i) AppendSamples(bgr, r.lid[i], r.lashes[i], &lashes);
  return ByGrey(std::move(lashes), kLashGrey);
}

// The skin's colours at the strip's points (row by row, as StripOf): along the eye, the
// skin under the lower lid as drawn, column by column (a shut lid is skin that catches the
// light as that skin does; the open eye's surround under the brow is often in shadow or eye
// shadow); toward the columns beyond the corners, what is drawn there, row by row, fading out
// before the eye's middle, so that the strips' sides meet the face without an edge.
std::vector<cv::Vec3f> SkinColours(const cv::Mat& face, cv::Point2d origin, const Points& strip,
                                   const EyeRows& drawn) {
  const Points lower = LidRow({drawn.eye[0], drawn.eye[5], drawn.eye[4], drawn.eye[3]}, drawn.eye);
  std::vector<cv::Vec3f> under;
  for (int i = 0; i < kColumns; ++i) {
    const cv::Point2d down = -drawn.up * (drawn.width * std::max(0.5, ColumnHeight(i)));
    under.push_back(AlongSegment(face, lower[i] + kUnderFrom * down - origin,
                                 lower[i] + kUnderTo * down - origin, 0.5));
  }
  std::vector<cv::Vec3f> out;
  for (int row = 0; row < kRows; ++row) {
    const cv::Vec3f left = ColourAt(face, strip[kColumns * row] - origin),
                    right = ColourAt(face, strip[kColumns * row + kColumns - 1] - origin);
    for (int i = 0; i < kColumns; ++i) {
      // The sides' colours reach in only as far as the corners' columns: a linear blend kept
      // half of a dark surround's colour in the lid's middle (d10).
      const double u = double(i) / (kColumns - 1);
      const float from_left = float(1 - Smoothstep(0.0, kSidesReach, u)),
                  from_right = float(1 - Smoothstep(0.0, kSidesReach, 1 - u));
      out.push_back(under[i] + from_left * (left - under.front()) +
                    from_right * (right - under.back()));
    }
  }
  return out;
}

// The strips' texture for one eye: a cell of kCell px square between each two neighbouring
// points, the skin's colours interpolated across it, and the first row of cells (the lid to
// the lashes' top) the lashes' dark, turning to skin toward their top and at the corners.
constexpr int kCell = 8;
constexpr int kStripWidth = kCell * (kColumns - 1) + 1, kStripHeight = kCell * (kRows - 1) + 1;
void PaintStrip(const std::vector<cv::Vec3f>& skin, const cv::Vec3f& lashes, cv::Mat3b into) {
  for (int y = 0; y < into.rows; ++y) {
    const double v = double(y) / kCell;
    const int row = std::clamp(static_cast<int>(v), 0, kRows - 2);
    const float fv = float(v - row);
    const double lash_dark = 1 - Smoothstep(kLashDarkTo, 1.0, v);
    for (int x = 0; x < into.cols; ++x) {
      const double u = double(x) / kCell;
      const int i = std::clamp(static_cast<int>(u), 0, kColumns - 2);
      const float fu = float(u - i);
      auto node = [&](int r, int c) { return skin[kColumns * r + c]; };
      const cv::Vec3f colour = (1 - fv) * ((1 - fu) * node(row, i) + fu * node(row, i + 1)) +
                               fv * ((1 - fu) * node(row + 1, i) + fu * node(row + 1, i + 1));
      const double lash = lash_dark * Smoothstep(0.5, 1.5, std::min(u, kColumns - 1 - u));
      into(y, x) = colour + float(lash) * (lashes - colour);
    }
  }
}

// One eye's strip points as drawn, row by row: the upper lid, the lashes' top above it, the
// skin drawn whole, and the skin's top toward the brow.
Points StripOf(const EyeRows& r) {
  Points whole, top, out;
  for (int i = 0; i < kColumns; ++i) {
    // The skin's top above the lashes' whatever the brow does (a frown lowers it).
    const double rise = std::max((BrowAt(r, i) - r.lashes[i]).dot(r.up) * kSkinTop, 0.05 * r.width);
    whole.push_back(r.lashes[i] + kSkinWhole * rise * r.up);
    top.push_back(r.lashes[i] + rise * r.up);
  }
  Append(&out, {r.lid, r.lashes, whole, top});
  return out;
}

}  // namespace

LidPainter::LidPainter(const std::vector<TexturePhoto>& photos, const FaceLayout& layout)
    : layout_(layout) {
  for (const TexturePhoto& p : photos) {
    cv::Mat gray;
    cv::cvtColor(p.image, gray, cv::COLOR_BGR2GRAY);
    std::array<double, 2> share{};
    std::array<cv::Vec3f, 2> lashes;
    for (int e = 0; e < 2; ++e) {
      share[e] = LashShare(gray, EyeOf(p.points, layout_, e), BrowOf(p.points, layout_, e));
      lashes[e] = LashColourOf(p.image, EyeRowsOf(p.points, layout_, e, share[e]));
    }
    lash_share_.push_back(share);
    lash_colour_.push_back(lashes);
  }
  // The texture's grid: the eyes' strips side by side, a cell apart.
  for (int e = 0; e < 2; ++e)
    for (int row = 0; row < kRows; ++row)
      for (int i = 0; i < kColumns; ++i)
        texture_points_.emplace_back(e * (kStripWidth + kCell) + kCell * i, kCell * row);
  triangles_ = StripTriangles();
}

void LidPainter::Paint(SynthesizedFace* face, const Points& drawn, const Points& rest,
                       const std::vector<BlendSource>& sources, cv::Size canvas) const {
  if (face->roi.empty() || sources.empty() || rest.empty()) return;
  std::array<double, 2> closed{}, shut{}, share{};
  std::array<cv::Vec3f, 2> lashes{};
  for (int e = 0; e < 2; ++e) {
    const double at_rest = EyeOpening(rest, layout_, e);
    const double closure = at_rest > 0 ? 1 - EyeOpening(drawn, layout_, e) / at_rest : 0.0;
    closed[e] = Ramp(closure, kLidsFrom, kLidsWhole);
    shut[e] = Ramp(closure, kShutFrom, kShutAt);
    for (const BlendSource& s : sources) {
      share[e] += s.weight * lash_share_[s.photo][e];
      lashes[e] += float(s.weight) * lash_colour_[s.photo][e];
    }
  }
  if (closed[0] <= 0 && closed[1] <= 0) return;
  // The strips' texture, painted for this frame on the grid of texture_points_.
  cv::Mat3b texture(kStripHeight, 2 * kStripWidth + kCell, cv::Vec3b(0, 0, 0));
  const cv::Point2d origin(face->roi.x, face->roi.y);
  Points strip;
  for (int e = 0; e < 2; ++e) {
    const EyeRows rows = EyeRowsOf(drawn, layout_, e, share[e], shut[e]);
    const Points eye_strip = StripOf(rows);
    PaintStrip(SkinColours(face->bgr, origin, eye_strip, rows), lashes[e],
               texture(cv::Rect(e * (kStripWidth + kCell), 0, kStripWidth, kStripHeight)));
    strip.insert(strip.end(), eye_strip.begin(), eye_strip.end());
  }
  const TextureMapper mapper({{texture, texture_points_}}, triangles_);
  FaceRequest request(strip, {}, {{0, 1.0}}, canvas, false);
  request.point_alpha.assign(2 * kPerEye, 0.f);
  for (int e = 0; e < 2; ++e)
    for (int row = 0; row + 1 < kRows; ++row)
      for (int i = 1; i + 1 < kColumns; ++i)
        request.point_alpha[kPerEye * e + kColumns * row + i] = float(closed[e] * kRowAlpha[row]);
  const SynthesizedFace lids = mapper.Synthesize(request);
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
