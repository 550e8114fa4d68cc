#include "stages/composite/compositor.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

namespace retarget {

namespace {

// The share of the face's own fade (its opacity from 1 down to 0) that is shown fully opaque.
constexpr double kOpaqueShare = 0.6;

// How much darker than skin, against its lightness's spread, counts as far from it: over this
// share of the spreads that count (shading darkens skin more than it moves its chroma).
constexpr double kDarkShare = 1.5;

// The performer's brows looked for in the frame: a run of pixels darker than the skin by
// kBrowDarker spreads of its lightness, that starts at most kBrowRunStart above the brows'
// points, is no taller than kBrowRunLongest, and has skin above it for kBrowSkinAbove (as
// shares of the eyes' distance).
constexpr double kBrowDarker = 2.5;
constexpr double kBrowRunStart = 0.35, kBrowRunLongest = 0.3, kBrowSkinAbove = 0.1;
constexpr double kBrowPastEnds = 0.1;  // how far a brow is looked for past its end points

// A brow is filled from the skin around it where at least this share of what is around is
// skin; less (its end in the hair), and in proportion less of it is filled.
constexpr double kFillSupport = 0.4;

// What a brow is filled from is no darker than the skin's centre by this many spreads of its
// lightness: a brow's soft edge is not.
constexpr double kFillDarkest = 1.0;

// How far around the brows found in the frame what is not lit skin is taken for what is
// left of them (a share of the eyes' distance).
constexpr double kBrowLeftReach = 0.15;

std::vector<cv::Point> Polygon(const Points& points, const std::vector<int>& idx, cv::Point2d at) {
  std::vector<cv::Point> polygon;
  for (int i : idx) polygon.emplace_back(cvRound(points[i].x - at.x), cvRound(points[i].y - at.y));
  return polygon;
}

cv::Mat OutlineMask(const Points& points, const std::vector<int>& outline, const cv::Rect& roi) {
  std::vector<cv::Point> polygon;
  const cv::Point2d at(roi.x, roi.y);
  if (outline.empty()) {
    std::vector<cv::Point2f> all, hull;
    for (const auto& p : points)
      if (IsKnown(p)) all.emplace_back(p);
    cv::convexHull(all, hull);
    for (const auto& p : hull) polygon.emplace_back(cvRound(p.x - at.x), cvRound(p.y - at.y));
  } else {
    polygon = Polygon(points, outline, at);
  }
  cv::Mat mask = cv::Mat::zeros(roi.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, 255, cv::LINE_8);
  return mask;
}

// The face's size: the eyes' distance, or (without features) half the points' box.
double FaceUnit(const Points& p, const FaceLayout& l) {
  if (l.has_features()) return std::max(1.0, EyeDistance(p, l));
  const cv::Rect2d box = KnownBounds(p);
  return std::max(1.0, 0.5 * std::max(box.width, box.height));
}

// Alpha rising smoothly (smoothstep) with the distance inside the mask's edge, where the
// ROI's edge counts as an edge: 0 on and outside it, 1 from r px in; every pixel outside
// the mask keeps exactly 0. The distance is smooth, so it is computed on the mask scaled
// down as far as the ramp keeps about 6 px (shrunk to where the mask is whole, so it
// stays inside), and scaled back up. `peak` is the largest alpha.
cv::Mat FeatherAlpha(const cv::Mat& mask, int r, float* peak) {
  cv::Mat alpha;
  if (r == 0) {
    mask.convertTo(alpha, CV_32F, 1.0 / 255);
    *peak = 1.f;
    return alpha;
  }
  const int f = std::clamp(r / 6, 1, 4);
  cv::Mat small = mask;
  if (f > 1) {
    // Padded (outside the ROI is outside the mask) to whole small pixels: OpenCV's fast
    // area averaging, and the way back up is an exact factor f.
    cv::Mat padded;
    cv::copyMakeBorder(mask, padded, 0, (f - mask.rows % f) % f, 0, (f - mask.cols % f) % f,
                       cv::BORDER_CONSTANT, 0);
    cv::resize(padded, small, {padded.cols / f, padded.rows / f}, 0, 0, cv::INTER_AREA);
    cv::threshold(small, small, 254, 255, cv::THRESH_BINARY);
  }
  cv::Mat inside, distance;
  cv::copyMakeBorder(small, inside, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(inside, distance, cv::DIST_L2, cv::DIST_MASK_5);
  distance = distance(cv::Rect(1, 1, small.cols, small.rows));
  const float scale = float(f) / float(r), offset = 1.f / float(r);
  cv::Mat ramp(distance.size(), CV_32F);
  *peak = 0;
  for (int y = 0; y < ramp.rows; ++y) {
    const float* d = distance.ptr<float>(y);
    float* a = ramp.ptr<float>(y);
    for (int x = 0; x < ramp.cols; ++x) {
      const float t = std::clamp(d[x] * scale - offset, 0.f, 1.f);
      a[x] = t * t * (3.f - 2.f * t);
      *peak = std::max(*peak, a[x]);
    }
  }
  if (f > 1) {
    cv::resize(ramp, alpha, {ramp.cols * f, ramp.rows * f}, 0, 0, cv::INTER_LINEAR);
    alpha = alpha(cv::Rect(0, 0, mask.cols, mask.rows));
  } else {
    alpha = ramp;
  }
  alpha.setTo(0, mask == 0);
  return alpha;
}

// Up the face: the eye line turned a quarter left (y points down), unit length.
cv::Point2d FaceUp(const Points& p, const FaceLayout& l) {
  const cv::Point2d a = Centroid(p, l.eyes[0]), b = Centroid(p, l.eyes[1]);
  const cv::Point2d axis = (b - a) * (1.0 / std::max(1e-9, cv::norm(b - a)));
  return {axis.y, -axis.x};
}

// The brows' point indices, each outer to inner: the image-left brow, then the other.
std::array<std::vector<int>, 2> BrowsOf(const FaceLayout& l) {
  const auto half = l.brows.begin() + static_cast<long>(l.brows.size() / 2);
  return {std::vector<int>(l.brows.begin(), half), std::vector<int>(half, l.brows.end())};
}

// The box around `points` grown by `reach` each way, within `bounds`.
cv::Rect Around(const Points& points, int reach, const cv::Rect& bounds) {
  const cv::Rect2d box = KnownBounds(points);
  return cv::Rect(int(box.x) - reach, int(box.y) - reach, int(box.width) + 2 * reach,
                  int(box.height) + 2 * reach) &
         bounds;
}

// The performer's points with a forehead band above the brows, the way the drawn face has
// one: each brow point moved up (perpendicular to the eye line) by half the eyes' distance.
Points WithForehead(const Points& p, const FaceLayout& l, double unit) {
  Points out = p;
  const cv::Point2d up = FaceUp(p, l);
  for (int k : l.brows) out.push_back(p[k] + up * (0.5 * unit));
  return out;
}

// The eyes' surround that is never skin nor cover, across the eye over its width (along it,
// 1.7 widths: past each corner by a third of the width).
constexpr double kSurround = 0.9;

// Skin: inside the outline (and `also`, when given), without the eyes, brows, lips and
// nostrils of `p` (their colours are not the skin's), and a little in from the edge.
cv::Mat SkinMask(const Points& p, const std::vector<int>& outline, const FaceLayout& l,
                 const cv::Rect& roi, double unit, const cv::Mat& also = {}) {
  cv::Mat skin = OutlineMask(p, outline, roi);
  if (!also.empty()) skin |= also;
  if (!l.has_features()) return skin;
  const cv::Point2d at(roi.x, roi.y);
  auto thick = [&](double share) {
    return std::max(1, static_cast<int>(std::lround(share * unit)));
  };
  for (const auto& eye : l.eyes) {
    const auto poly = Polygon(p, eye, at);
    cv::fillPoly(skin, std::vector<std::vector<cv::Point>>{poly}, 0);
    // Wide: lashes and eyeliner reach well past the lids' points, and are never cover.
    cv::polylines(skin, std::vector<std::vector<cv::Point>>{poly}, true, 0, thick(0.3));
    // Nor where they reach with the eye shut (the lids' points then a line, the lashes hanging
    // below it) or past the outer corner (an eyeliner's wing): the eye's surround, sized by
    // its width, which a blink does not change.
    const cv::Point2d a = p[eye[0]] - at, b = p[eye[3]] - at;
    const double width = cv::norm(b - a);
    if (width > 0)
      cv::ellipse(skin,
                  cv::RotatedRect(0.5 * (a + b), cv::Size2d(1.7 * width, kSurround * width),
                                  float(std::atan2(b.y - a.y, b.x - a.x) * 180 / M_PI)),
                  0, -1);
  }
  for (const auto& brow : BrowsOf(l))
    cv::polylines(skin, std::vector<std::vector<cv::Point>>{Polygon(p, brow, at)}, false, 0,
                  thick(0.35));  // wide: a brow edge is never cover
  const auto lips = Polygon(p, l.outer_lips, at);
  cv::fillPoly(skin, std::vector<std::vector<cv::Point>>{lips}, 0);
  cv::polylines(skin, std::vector<std::vector<cv::Point>>{lips}, true, 0, thick(0.1));
  cv::polylines(skin, std::vector<std::vector<cv::Point>>{Polygon(p, {31, 32, 33, 34, 35}, at)},
                false, 0, thick(0.12));
  cv::erode(skin, skin, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  return skin;
}

// A robust centre and spread of each channel over `mask`: median and 1.48 MAD (what covers
// the skin must not widen the skin's own model). `lab`: float, 3 channels.
void RobustStats(const cv::Mat& lab, const cv::Mat& mask, cv::Vec3d* centre, cv::Vec3d* spread) {
  std::vector<float> values[3];
  const int step = lab.total() > 4000 ? 2 : 1;  // a sample is as good, and a quarter the cost
  for (int y = 0; y < lab.rows; y += step) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < lab.cols; x += step)
      if (m[x])
        for (int c = 0; c < 3; ++c) values[c].push_back(p[x][c]);
  }
  for (int c = 0; c < 3; ++c) {
    auto& v = values[c];
    if (v.empty()) {
      (*centre)[c] = 0, (*spread)[c] = 1;
      continue;
    }
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const float median = v[v.size() / 2];
    for (auto& x : v) x = std::abs(x - median);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    (*centre)[c] = median;
    (*spread)[c] = std::max(1.0, 1.4826 * v[v.size() / 2]);
  }
}

// The cheeks, where skin is smoothest: what its sharpness and grain are judged on. The
// cheeks' polygons drawn two thirds their size about their middles: clear of the jaw's edge
// (hair, background) and of the nose's and eyes' lines.
cv::Mat CheekMask(const Points& p, const FaceLayout& l, const cv::Rect& roi, const cv::Mat& skin) {
  cv::Mat cheeks = cv::Mat::zeros(roi.size(), CV_8U);
  for (const auto& cheek : l.cheeks) {
    if (cheek.empty()) continue;  // a scheme without features: the skin as a whole
    cv::Point2d centre(0, 0);
    for (int k : cheek) centre += p[k] * (1.0 / double(cheek.size()));
    std::vector<cv::Point> poly;
    for (int k : cheek) {
      const cv::Point2d q = centre + (p[k] - centre) * (2.0 / 3.0);
      poly.emplace_back(cvRound(q.x - roi.x), cvRound(q.y - roi.y));
    }
    cv::fillPoly(cheeks, std::vector<std::vector<cv::Point>>{poly}, 255);
  }
  cheeks &= skin;
  return cv::countNonZero(cheeks) >= 20 ? cheeks : skin;
}

// A one-channel image as `channels` equal channels.
cv::Mat Replicated(const cv::Mat& one, int channels) {
  if (channels == 1) return one;
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>(channels, one), out);
  return out;
}

// The low-pass of every channel of `image` over `mask` (a normalised convolution: what is
// outside the mask is filled from the skin around it). Low-frequency, so computed on a copy
// scaled down until sigma is about 3 px. `support`: the share of the mask around each pixel.
cv::Mat MaskedLowPass(const cv::Mat& image, const cv::Mat& mask, double sigma,
                      cv::Mat* support = nullptr) {
  const int factor = std::max(1, int(sigma / 3.0));
  const cv::Size small(std::max(1, image.cols / factor), std::max(1, image.rows / factor));
  cv::Mat weight, value;
  mask.convertTo(weight, CV_32F, 1.0 / 255);
  value = image.mul(Replicated(weight, image.channels()));
  cv::resize(value, value, small, 0, 0, cv::INTER_AREA);
  cv::resize(weight, weight, small, 0, 0, cv::INTER_AREA);
  const double s = sigma / factor;
  cv::GaussianBlur(value, value, {0, 0}, s);
  cv::GaussianBlur(weight, weight, {0, 0}, s);
  cv::Mat low = value / Replicated(cv::max(weight, 1e-4), image.channels());
  cv::resize(low, low, image.size(), 0, 0, cv::INTER_LINEAR);
  if (support) cv::resize(weight, *support, image.size(), 0, 0, cv::INTER_LINEAR);
  return low;
}

// The high-frequency energy of grey `image` over `mask`: the spread of what a small blur
// takes, computed over the mask's box only.
double HighFrequency(const cv::Mat& image, const cv::Mat& mask) {
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return 0;
  const cv::Rect grown =
      (box - cv::Point(3, 3) + cv::Size(6, 6)) & cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat grey, blurred;
  image(grown).convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, blurred, {0, 0}, 1.0);
  cv::Scalar m, s;
  cv::meanStdDev(grey - blurred, m, s, mask(grown));
  return s[0];
}

// A blur below this sigma (px) leaves 8-bit pixels as they are; grain below this spread too.
constexpr double kLeastBlurSigma = 0.2, kLeastGrain = 0.25;

// Pulls `value` toward its previous one: a delay of about `lag` frames.
template <class T>
void Follow(T* previous, const T& value, double lag, bool primed) {
  if (!primed) {
    *previous = value;
    return;
  }
  const double k = 1.0 / (1.0 + lag);
  *previous = *previous + k * (value - *previous);
}

// A skin's colour: its robust centre and spread (Lab, as BgrToLab gives), and the distance
// in spreads past which a pixel is not that skin.
struct SkinColour {
  cv::Vec3d centre, spread;
  double sigmas = 4;
};

// How far a pixel is from the skin's colour, in spreads: its chroma's distance, or how much
// darker it is over kDarkShare (lighter is light, not cover). Cover past the skin's `sigmas`.
double SkinDistance(const cv::Vec3f& p, const SkinColour& skin) {
  const cv::Vec3d &centre = skin.centre, &spread = skin.spread;
  const double da = (p[1] - centre[1]) / spread[1], db = (p[2] - centre[2]) / spread[2];
  const double dark = (centre[0] - p[0]) / spread[0];
  return std::max(std::sqrt(da * da + db * db), dark / kDarkShare);
}

// The face and the frame under it at a working scale (the eyes about 32 px apart):
// everything low-frequency (statistics, shading, tone, occlusion) is the same there and
// costs a fraction.
constexpr double kWorkEyes = 32;
struct WorkScale {
  double scale = 1;               // working pixels per frame pixel
  cv::Mat face, frame;            // Lab, float (8-bit Lab units: L 0..255, a and b around 128)
  cv::Mat face_skin, frame_skin;  // the skin areas (with the forehead band): the shading
  cv::Mat face_sure, frame_sure;  // sure skin, below the brows: the statistics
  cv::Mat frame_cover;            // where the performer's cover is looked for
  cv::Mat face_band;              // the subject's forehead band: where its photo's cover is
  SkinColour face_colour, frame_colour;  // of the skins, robust
};

// 8-bit BGR to CIELAB (D65, sRGB), float in OpenCV's 8-bit Lab units (L 0..255, a and b
// around 128), as cv::cvtColor's 8-bit conversion but several times faster: tables for the
// sRGB curve and the cube root.
cv::Mat BgrToLab(const cv::Mat& bgr) {
  static const auto tables = [] {
    struct Tables {
      std::array<float, 256> linear;
      std::array<float, 4097> root;  // f(t) of CIELAB on t in [0, 1]
    } t;
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t.linear[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    for (int i = 0; i <= 4096; ++i) {
      const double v = i / 4096.0;
      t.root[i] = float(v > 0.008856 ? std::cbrt(v) : 7.787 * v + 16.0 / 116);
    }
    return t;
  }();
  auto f = [&](float v) {
    const float x = std::clamp(v, 0.f, 1.f) * 4096.f;
    const int i = std::min(4095, int(x));
    return tables.root[i] + (x - float(i)) * (tables.root[i + 1] - tables.root[i]);
  };
  cv::Mat lab(bgr.size(), CV_32FC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* o = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float b = tables.linear[p[x][0]], g = tables.linear[p[x][1]],
                  r = tables.linear[p[x][2]];
      const float fx = f((0.412453f * r + 0.357580f * g + 0.180423f * b) / 0.950456f);
      const float fy = f(0.212671f * r + 0.715160f * g + 0.072169f * b);
      const float fz = f((0.019334f * r + 0.119193f * g + 0.950227f * b) / 1.088754f);
      o[x] = {(116.f * fy - 16.f) * 2.55f, 500.f * (fx - fy) + 128.f, 200.f * (fy - fz) + 128.f};
    }
  }
  return lab;
}

cv::Mat SmallLab(const cv::Mat& bgr, cv::Size size) {
  cv::Mat small;
  cv::resize(bgr, small, size, 0, 0, cv::INTER_AREA);
  return BgrToLab(small);
}

cv::Mat SmallMask(const cv::Mat& mask, cv::Size size) {
  cv::Mat small;
  cv::resize(mask, small, size, 0, 0, cv::INTER_AREA);
  cv::threshold(small, small, 200, 255, cv::THRESH_BINARY);
  return small;
}

// The tone as a correction of the subject's face at the working scale, in BGR (what the face
// is to become, computed in Lab, less what it is): a smooth map, added at full size where a
// pixel costs an addition.
struct ToneMap {
  cv::Mat bgr;  // float, 3 channels, working scale
};

// CIELAB (float, OpenCV's 8-bit units as BgrToLab gives) back to BGR, float 0..255: the
// inverse of BgrToLab, with a table for the sRGB curve.
cv::Mat LabToBgr(const cv::Mat& lab) {
  static const auto gamma = [] {
    std::array<float, 4097> t;
    for (int i = 0; i <= 4096; ++i) {
      const double c = i / 4096.0;
      t[i] = float(255.0 * (c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055));
    }
    return t;
  }();
  auto encoded = [&](float v) {
    const float x = std::clamp(v, 0.f, 1.f) * 4096.f;
    const int i = std::min(4095, int(x));
    return gamma[i] + (x - float(i)) * (gamma[i + 1] - gamma[i]);
  };
  auto inverse_f = [](float f) { return f > 6.f / 29 ? f * f * f : (f - 16.f / 116) / 7.787f; };
  cv::Mat bgr(lab.size(), CV_32FC3);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = bgr.ptr<cv::Vec3f>(y);
    for (int x = 0; x < lab.cols; ++x) {
      const float fy = (p[x][0] / 2.55f + 16.f) / 116.f;
      const float fx = fy + (p[x][1] - 128.f) / 500.f, fz = fy - (p[x][2] - 128.f) / 200.f;
      const float X = 0.950456f * inverse_f(fx), Y = inverse_f(fy), Z = 1.088754f * inverse_f(fz);
      o[x] = {encoded(0.055648f * X - 0.204043f * Y + 1.057311f * Z),
              encoded(-0.969256f * X + 1.875991f * Y + 0.041556f * Z),
              encoded(3.240479f * X - 1.53715f * Y - 0.498535f * Z)};
    }
  }
  return bgr;
}

// The subject's face in the performer's tone and light, in Lab: lightness by the performer's
// shading (the two skins' low-passes exchanged, the subject's detail kept); chroma by the
// performer's skin tone where it lies (their low-pass of the skin's chroma for the
// subject's: a flush on the cheeks, a paler forehead), the subject's chroma detail scaled by
// the spreads' ratio, bounded (more would saturate lips and eyes). Dark pixels (the mouth's
// inside, pupils, lashes) keep their chroma: a skin's would tint them.
ToneMap Tone(const WorkScale& w, double unit, const CompositeOptions& options,
             CompositeState* state, bool primed) {
  Follow(&state->subject_std, w.face_colour.spread, options.temporal_smoothing, primed);
  Follow(&state->performer_std, w.frame_colour.spread, options.temporal_smoothing, primed);
  const double sigma = std::max(1.0, options.color_sigma_frac * unit * w.scale);
  std::vector<cv::Mat> face, theirs, own;
  cv::split(w.face, face);
  cv::split(MaskedLowPass(w.frame, w.frame_skin, sigma), theirs);
  cv::split(MaskedLowPass(w.face, w.face_skin, sigma), own);
  std::vector<cv::Mat> toned(3);
  toned[0] = face[0] + theirs[0] - own[0];
  cv::Mat dark;  // 8-bit Lab: L 20..70 is 8..28 of 100
  cv::min(cv::max((face[0] - 20.0) / 50.0, 0.0), 1.0, dark);
  for (int c = 1; c < 3; ++c) {
    const double gain = std::clamp(state->performer_std[c] / state->subject_std[c], 0.5, 1.2);
    const cv::Mat chroma = (face[c] - own[c]) * gain + theirs[c];
    toned[c] = face[c] + dark.mul(chroma - face[c]);
  }
  cv::Mat toned_lab;
  cv::merge(toned, toned_lab);
  return {LabToBgr(toned_lab) - LabToBgr(w.face)};
}

// 16 bytes as four vectors of floats, and back: rounded as cv::saturate_cast rounds (to
// nearest, ties to even) and saturated.
void ToFloats(const cv::v_uint8x16& v, cv::v_float32x4 (&f)[4]) {
  cv::v_uint16x8 half[2];
  cv::v_expand(v, half[0], half[1]);
  for (int h = 0; h < 2; ++h) {
    cv::v_uint32x4 quarter[2];
    cv::v_expand(half[h], quarter[0], quarter[1]);
    for (int q = 0; q < 2; ++q) f[2 * h + q] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(quarter[q]));
  }
}
cv::v_uint8x16 FromFloats(const cv::v_float32x4 (&f)[4]) {
  return cv::v_pack_u(cv::v_pack(cv::v_round(f[0]), cv::v_round(f[1])),
                      cv::v_pack(cv::v_round(f[2]), cv::v_round(f[3])));
}

// A map of working scale `factor` up to `size` (the last partial block as the last pixel):
// one replicated pixel past the map's edge, so the full-size result is a view, not a copy.
cv::Mat Upscaled(const cv::Mat& map, int factor, cv::Size size) {
  cv::Mat padded = map, up;
  const int right = size.width > map.cols * factor, bottom = size.height > map.rows * factor;
  if (right || bottom) cv::copyMakeBorder(map, padded, 0, bottom, 0, right, cv::BORDER_REPLICATE);
  cv::resize(padded, up, {padded.cols * factor, padded.rows * factor}, 0, 0, cv::INTER_LINEAR);
  return up(cv::Rect(0, 0, size.width, size.height));
}

// The tone applied at full size, 16 values at a time.
cv::Mat ApplyTone(const cv::Mat& face_bgr, const ToneMap& t, int factor) {
  const cv::Size size = face_bgr.size();
  const cv::Mat delta = Upscaled(t.bgr, factor, size);
  cv::Mat toned(size, CV_8UC3);
  const int n = 3 * size.width;
  for (int r = 0; r < size.height; ++r) {
    const uchar* p = face_bgr.ptr<uchar>(r);
    const float* d = delta.ptr<float>(r);
    uchar* o = toned.ptr<uchar>(r);
    int x = 0;
    for (; x + 16 <= n; x += 16) {
      cv::v_float32x4 f[4];
      ToFloats(cv::v_load(p + x), f);
      for (int q = 0; q < 4; ++q) f[q] = f[q] + cv::v_load(d + x + 4 * q);
      cv::v_store(o + x, FromFloats(f));
    }
    for (; x < n; ++x) o[x] = cv::saturate_cast<uchar>(p[x] + d[x]);
  }
  return toned;
}

// The face's sharpness and grain matched to the performer's skin, on lightness as a viewer
// sees it: a photo sharper than the video is blurred, a softer one sharpened, and grain where
// detail alone falls short. Judged on the cheeks.
void MatchGrain(cv::Mat& face_bgr, const cv::Mat& frame_bgr, const cv::Mat& face_cheeks,
                const cv::Mat& frame_cheeks, const CompositeOptions& options, CompositeState* state,
                bool primed, uint64_t seed) {
  // Grey only around the cheeks (with room for the blurs below).
  auto around = [](const cv::Mat& mask, int margin) {
    const cv::Rect box = cv::boundingRect(mask);
    return (box - cv::Point(margin, margin) + cv::Size(2 * margin, 2 * margin)) &
           cv::Rect(0, 0, mask.cols, mask.rows);
  };
  const cv::Rect face_box = around(face_cheeks, 12), frame_box = around(frame_cheeks, 4);
  cv::Mat patch, frame_grey;
  cv::cvtColor(face_bgr(face_box), patch, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame_bgr(frame_box), frame_grey, cv::COLOR_BGR2GRAY);
  const cv::Mat patch_mask = face_cheeks(face_box);
  const double want = HighFrequency(frame_grey, frame_cheeks(frame_box));
  const double have = HighFrequency(patch, patch_mask);
  // Each amount is a continuous function of the two energies (0 where they agree) and
  // follows its previous frame's: a decision that switched at a threshold made the face turn
  // sharper or softer from one frame to the next.
  double blur = 0;
  if (have > want) {
    // The blur that brings the energy down to the performer's: bracketed among a few, then
    // interpolated (the energy falls smoothly with the blur).
    double s0 = 0, e0 = have;
    cv::Mat blurred;
    for (const double s : {0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0}) {
      cv::GaussianBlur(patch, blurred, {0, 0}, s);
      const double e = HighFrequency(blurred, patch_mask);
      blur = s;
      if (e <= want) {
        blur = s0 + (s - s0) * (e0 - want) / std::max(1e-9, e0 - e);
        break;
      }
      s0 = s, e0 = e;
    }
  }
  // A softer photo is sharpened (its own detail brought up, an unsharp mask whose amount
  // raises the energy about in proportion).
  const double sharpen = have < want ? std::clamp(want / std::max(have, 1e-6) - 1, 0.0, 1.5) : 0;
  Follow(&state->blur_sigma, blur, options.temporal_smoothing, primed);
  Follow(&state->sharpen, sharpen, options.temporal_smoothing, primed);
  // Both as followed (while one eases out the other eases in); a sigma this small is the
  // identity, as is a sharpening of 0.
  if (state->blur_sigma > kLeastBlurSigma) {
    cv::GaussianBlur(face_bgr, face_bgr, {0, 0}, state->blur_sigma);
    cv::GaussianBlur(patch, patch, {0, 0}, state->blur_sigma);
  }
  if (state->sharpen > 0) {
    cv::Mat soft;
    cv::GaussianBlur(face_bgr, soft, {0, 0}, 1.0);
    cv::addWeighted(face_bgr, 1 + state->sharpen, soft, -state->sharpen, 0, face_bgr);
  }
  const double now =
      (state->blur_sigma > kLeastBlurSigma ? HighFrequency(patch, patch_mask) : have) *
      (1 + state->sharpen);
  // What detail cannot bring is sensor noise: grain, kept short of the video's (noise that
  // is not there would be worse than a little less of it). White noise keeps about 0.8 of its
  // spread through the high-pass above.
  const double goal = 0.85 * want;
  const double grain = now < goal ? std::sqrt(goal * goal - now * now) / 0.8 : 0.0;
  Follow(&state->grain, grain, options.temporal_smoothing, primed);
  if (state->grain > kLeastGrain) {
    cv::Mat noise(face_bgr.size(), CV_16S);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, state->grain);
    cv::Mat wide, noise3;
    face_bgr.convertTo(wide, CV_16SC3);
    cv::merge(std::vector<cv::Mat>{noise, noise, noise}, noise3);
    wide += noise3;
    wide.convertTo(face_bgr, CV_8UC3);
  }
}

// Whether a pixel is lit skin's lightness: no darker than kFillDarkest spreads below the
// skin's centre (a brow's soft edge, a lid's shadow are).
bool LitSkin(const cv::Vec3f& p, const SkinColour& skin) {
  return p[0] >= skin.centre[0] - kFillDarkest * skin.spread[0];
}

// Whether a pixel is as dark against the skin as a brow is.
bool BrowDark(const cv::Vec3f& p, const SkinColour& skin) {
  return (skin.centre[0] - p[0]) / skin.spread[0] > kBrowDarker;
}

// `skin` less what of `where` is not lit skin, with its soft edge; all at the working scale.
void KeepLitSkin(cv::Mat* skin, const cv::Mat& where, const cv::Mat& lab,
                 const SkinColour& colour) {
  cv::Mat unlit = cv::Mat::zeros(lab.size(), CV_8U);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    const uchar* in = where.ptr<uchar>(y);
    uchar* u = unlit.ptr<uchar>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (in[x] && !LitSkin(p[x], colour)) u[x] = 255;
  }
  cv::dilate(unlit, unlit, cv::Mat());  // with their soft edges
  *skin &= ~unlit;
}

// Where the performer's brows are looked for in the frame (FrameBrows): around their points,
// as far up as a brow and the skin above it reach.
cv::Rect BrowsSearchArea(const Points& p, const FaceLayout& l, double unit,
                         const cv::Rect& bounds) {
  const int reach = int(std::ceil((kBrowRunStart + kBrowRunLongest + kBrowSkinAbove) * unit)) + 2;
  return Around(PickPoints(p, l.brows), reach, bounds);
}

// The performer's own brows as the frame shows them: from each brow's points up the face,
// a run of pixels far darker than the skin that starts near the points and ends in lighter
// skin within a brow's height (a run that goes on is hair, and stays cover). The points of
// some brows (heavy or made up) lie along their lower edge or below it, so the brows are
// found in the image rather than drawn from the points alone. Looked at around the brows in
// `image` (past the face's box: what lies above them tells a brow from hair), `factor` times
// smaller; the mask returned is `roi`'s, full size. `skin`: the performer's.
cv::Mat FrameBrows(const cv::Mat& image, const Points& p, const FaceLayout& l, const cv::Rect& roi,
                   double unit, int factor, const SkinColour& skin) {
  const cv::Rect around = BrowsSearchArea(p, l, unit, cv::Rect(0, 0, image.cols, image.rows));
  cv::Mat brows = cv::Mat::zeros(roi.size(), CV_8U);
  if (around.width < factor || around.height < factor) return brows;
  const cv::Size small_size(around.width / factor, around.height / factor);
  const cv::Mat lab = SmallLab(image(cv::Rect(around.tl(), small_size * factor)), small_size);
  const double s_unit = unit / factor;
  auto small = [&](cv::Point2d q) { return (q - cv::Point2d(around.tl())) * (1.0 / factor); };
  auto full = [&](cv::Point2d q) {
    const cv::Point2d at = q * double(factor) + cv::Point2d(around.tl() - roi.tl());
    return cv::Point(cvRound(at.x), cvRound(at.y));
  };
  const cv::Point2d up = FaceUp(p, l);
  const cv::Rect inside(0, 0, lab.cols, lab.rows);
  // 1 far darker than the skin, 0 not, -1 not seen (past the image's edge).
  auto dark = [&](cv::Point2d q) {
    const cv::Point at(cvRound(q.x), cvRound(q.y));
    if (!inside.contains(at)) return -1;
    return BrowDark(lab.at<cv::Vec3f>(at), skin) ? 1 : 0;
  };
  const double start = kBrowRunStart * s_unit, longest = kBrowRunLongest * s_unit;
  const double skin_after = std::max(1.0, kBrowSkinAbove * s_unit);
  // The run up from `foot`: its first pixel, near the points; then past its last.
  auto run_up = [&](cv::Point2d foot) {
    double s = 0;
    while (s <= start && dark(foot + up * s) == 0) s += 0.5;
    if (s > start || dark(foot + up * s) < 0) return;
    const double first = s;
    while (s <= first + longest && dark(foot + up * s) == 1) s += 0.5;
    if (s > first + longest) return;  // hair: it goes on
    for (double t = s; t <= s + skin_after; t += 0.5)
      if (dark(foot + up * t) != 0) return;  // not seen to end in the forehead
    cv::line(brows, full(foot + up * first), full(foot + up * s), 255, factor + 1);
  };
  for (const auto& brow : BrowsOf(l)) {
    for (size_t i = 0; i + 1 < brow.size(); ++i) {
      cv::Point2d from = small(p[brow[i]]), to = small(p[brow[i + 1]]);
      // A brow reaches a little past its end points.
      const cv::Point2d past =
          (to - from) * (kBrowPastEnds * s_unit / std::max(1e-9, cv::norm(to - from)));
      if (i == 0) from -= past;
      if (i + 2 == brow.size()) to += past;
      const int steps = std::max(1, int(std::ceil(2 * cv::norm(to - from))));
      for (int k = 0; k <= steps; ++k) run_up(from + (to - from) * (double(k) / steps));
    }
  }
  return brows;
}

// Where something that is not skin covers the skin areas of a face: far from that skin's
// colour (chroma), or far darker. Soft-edged, 0..1, at the working scale.
cv::Mat Occlusion(const cv::Mat& lab, const cv::Mat& skin, const SkinColour& colour, double unit) {
  cv::Mat cover = cv::Mat::zeros(lab.size(), CV_32F);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    const uchar* in = skin.ptr<uchar>(y);
    float* c = cover.ptr<float>(y);
    for (int x = 0; x < lab.cols; ++x) {
      if (!in[x]) continue;
      c[x] = static_cast<float>(std::clamp(SkinDistance(p[x], colour) - colour.sigmas, 0.0, 1.0));
    }
  }
  const int grow = std::max(1, int(0.03 * unit));
  cv::dilate(cover, cover,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));
  cv::GaussianBlur(cover, cover, {0, 0}, std::max(0.7, 0.02 * unit));
  return cover;
}

// The performer's brows where the face does not cover them (brows raised above the subject's,
// or where the photo's forehead is hair and shows the frame): filled from the skin around, so
// one pair of brows shows, the subject's. The performer's brows: along their points, and
// `seen`, as the frame shows them (empty when not looked for).
void EraseUncoveredBrows(cv::Mat& target, const Points& performer, const cv::Mat& seen,
                         const FaceLayout& l, const cv::Rect& roi, const cv::Mat& alpha,
                         const cv::Mat& inside, double unit, const SkinColour* skin) {
  // Only the brows' neighbourhood is looked at (as far as `seen` reaches above them).
  const int reach = std::max(4, int((kBrowRunStart + kBrowRunLongest) * unit));
  const cv::Rect near = Around(PickPoints(performer, l.brows), reach, roi) - roi.tl();
  if (near.empty()) return;
  const cv::Point2d at(roi.x + near.x, roi.y + near.y);
  cv::Mat uncovered = cv::Mat::zeros(near.size(), CV_8U);
  for (const auto& brow : BrowsOf(l))
    cv::polylines(uncovered, std::vector<std::vector<cv::Point>>{Polygon(performer, brow, at)},
                  false, 255, std::max(1, int(std::lround(0.3 * unit))));
  if (!seen.empty()) uncovered |= seen(near);
  uncovered &= alpha(near) < 0.9f;
  cv::dilate(uncovered, uncovered, cv::Mat(), {-1, -1}, 1);
  uncovered &= inside(near);  // nothing outside the face's outline changes
  if (cv::countNonZero(uncovered) == 0) return;
  // Only around what is filled.
  const int margin = std::max(4, int(0.08 * unit));
  const cv::Rect box =
      (cv::boundingRect(uncovered) - cv::Point(margin, margin) + cv::Size(2 * margin, 2 * margin)) &
      cv::Rect(0, 0, near.width, near.height);
  cv::Mat patch = target(near)(box);
  uncovered = uncovered(box);
  // Filled with the skin's colour around (a low-pass of what is not filled and, where the
  // skin is known, looks like lit skin: lids, lashes and a brow's edge are not), over an edge
  // of a pixel or two.
  cv::Mat source = ~uncovered;
  if (skin) {
    const cv::Mat lab = BgrToLab(patch);
    for (int y = 0; y < patch.rows; ++y) {
      const cv::Vec3f* q = lab.ptr<cv::Vec3f>(y);
      uchar* m = source.ptr<uchar>(y);
      for (int x = 0; x < patch.cols; ++x)
        if (!LitSkin(q[x], *skin) || SkinDistance(q[x], *skin) > skin->sigmas) m[x] = 0;
    }
    if (cv::countNonZero(source) < 20) source = ~uncovered;
  }
  cv::Mat patch_f, weight;
  patch.convertTo(patch_f, CV_32FC3);
  cv::Mat support;
  const cv::Mat skin_colour = MaskedLowPass(patch_f, source, std::max(2.0, 0.15 * unit), &support);
  uncovered.convertTo(weight, CV_32F, 1.0 / 255);
  cv::GaussianBlur(weight, weight, {0, 0}, std::max(0.8, 0.02 * unit));
  weight.setTo(1.0, uncovered);
  weight.setTo(0.0, ~inside(near)(box));
  // Where little skin lies around (a brow's end in the hair), the frame stays.
  weight = weight.mul(cv::min(support * (1.0 / kFillSupport), 1.0));
  for (int y = 0; y < patch.rows; ++y) {
    const float* w = weight.ptr<float>(y);
    const cv::Vec3f* f = skin_colour.ptr<cv::Vec3f>(y);
    cv::Vec3b* d = patch.ptr<cv::Vec3b>(y);
    for (int x = 0; x < patch.cols; ++x)
      for (int c = 0; c < 3; ++c)
        d[x][c] = cv::saturate_cast<uchar>(w[x] * f[x][c] + (1.f - w[x]) * d[x][c]);
  }
}

// Where the face goes, as its opacity: inside its outline where it was textured, feathered,
// times its own opacity (the forehead band's fade, 1 to 0 up the band) held at 1 over the
// band's lower part, so that brows raised higher than the subject's stay covered. Empty when
// nothing would show. `mask`, `textured`: the hard masks.
cv::Mat FaceAlpha(const SynthesizedFace& face, const cv::Rect& roi, const cv::Rect& local,
                  double unit, const CompositeOptions& options, cv::Mat* mask, cv::Mat* textured) {
  cv::compare(face.mask(local), 0, *textured, cv::CMP_GT);
  cv::bitwise_and(OutlineMask(face.points, face.outline, roi), *textured, *mask);
  if (cv::countNonZero(*mask) == 0) return {};
  float peak = 0;
  cv::Mat alpha = FeatherAlpha(*mask, int(std::lround(options.feather_frac * unit)), &peak);
  if (peak <= 0) return {};  // too small to show
  cv::Mat opaque;
  face.mask(local).convertTo(opaque, CV_32F, 1.0 / (255 * kOpaqueShare));
  cv::min(opaque, 1.0, opaque);
  return alpha.mul(opaque);
}

// The performer's face where known, else the drawn one; with a forehead band like it.
Points PerformerFace(const SynthesizedFace& face, const Points& performer, const FaceLayout& layout,
                     double unit) {
  if (performer.empty() || performer.size() > face.points.size()) return face.points;
  Points own(face.points.begin(), face.points.begin() + performer.size());
  for (size_t k = 0; k < performer.size(); ++k)
    if (IsKnown(performer[k])) own[k] = performer[k];
  if (layout.has_features() && face.points.size() == performer.size() + layout.brows.size())
    own = WithForehead(own, layout, unit);
  return own.size() == face.points.size() ? own : face.points;
}

// The skin areas of the face and the frame at the working scale (a whole number `factor` of
// pixels per working pixel, over the part of the face they fill: OpenCV's fast area
// averaging), with their colours. The skin areas run up the forehead band, whose shading the
// face takes so that its top blends; the performer's cover is looked for wherever the face
// goes (its band wider than theirs or not). Sure skin lies below the brows: the band may be
// hair (a fringe, a low hairline), which in the statistics would pass for skin and hide
// itself.
struct FaceAndFrame {
  WorkScale w;
  int factor = 1;
  cv::Size small;
  cv::Rect whole;                 // the part of the box the working pixels cover
  cv::Mat face_sure, frame_sure;  // at full scale, for the grain
  bool found = false;             // enough sure skin on both
  bool usable = false;            // and at the working scale
};

FaceAndFrame SkinAtWorkScale(const cv::Mat& synthesized, const cv::Mat& target,
                             const SynthesizedFace& face, const Points& theirs,
                             const cv::Mat& textured, const FaceLayout& layout, const cv::Rect& roi,
                             double unit, const CompositeOptions& options) {
  FaceAndFrame s;
  const std::vector<int>& sure =
      layout.has_features() && !layout.outline.empty() ? layout.outline : face.outline;
  const cv::Mat face_skin = SkinMask(face.points, face.outline, layout, roi, unit) & textured;
  const cv::Mat frame_skin = SkinMask(theirs, face.outline, layout, roi, unit);
  const cv::Mat frame_cover = SkinMask(theirs, face.outline, layout, roi, unit,
                                       OutlineMask(face.points, face.outline, roi));
  s.face_sure = SkinMask(face.points, sure, layout, roi, unit) & textured;
  s.frame_sure = SkinMask(theirs, sure, layout, roi, unit);
  s.found = cv::countNonZero(s.frame_sure) >= 20 && cv::countNonZero(s.face_sure) >= 20;
  if (!s.found) return s;
  WorkScale& w = s.w;
  s.factor = std::max(1, int(unit / kWorkEyes));
  w.scale = 1.0 / s.factor;
  s.small = cv::Size(std::max(1, roi.width / s.factor), std::max(1, roi.height / s.factor));
  s.whole = cv::Rect(0, 0, std::min(roi.width, s.small.width * s.factor),
                     std::min(roi.height, s.small.height * s.factor));
  w.face = SmallLab(synthesized(s.whole), s.small);
  w.frame = SmallLab(target(s.whole), s.small);
  w.face_skin = SmallMask(face_skin(s.whole), s.small);
  w.frame_skin = SmallMask(frame_skin(s.whole), s.small);
  w.frame_cover = SmallMask(frame_cover(s.whole), s.small);
  w.face_band = w.face_skin & ~SmallMask(OutlineMask(face.points, sure, roi)(s.whole), s.small);
  w.face_sure = SmallMask(s.face_sure(s.whole), s.small);
  w.frame_sure = SmallMask(s.frame_sure(s.whole), s.small);
  s.usable = cv::countNonZero(w.face_sure) >= 10 && cv::countNonZero(w.frame_sure) >= 10;
  w.face_colour.sigmas = w.frame_colour.sigmas = options.occlusion_sigmas;
  RobustStats(w.face, w.face_sure, &w.face_colour.centre, &w.face_colour.spread);
  RobustStats(w.frame, w.frame_sure, &w.frame_colour.centre, &w.frame_colour.spread);
  return s;
}

// The performer's brows, wherever they lie, are neither their skin nor cover: taken out of
// both. Around them, what is not lit skin is what is left of them (a soft edge, a part too
// faint to find), not shading: it would darken the shading the face takes. Returns the brows
// at full scale.
cv::Mat SetFrameBrowsApart(const cv::Mat& image, const Points& theirs, const FaceLayout& layout,
                           const cv::Rect& roi, double unit, FaceAndFrame* s) {
  WorkScale& w = s->w;
  cv::Mat frame_brows = FrameBrows(image, theirs, layout, roi, unit, s->factor, w.frame_colour);
  cv::Mat small_brows;
  cv::resize(frame_brows(s->whole), small_brows, s->small, 0, 0, cv::INTER_AREA);
  small_brows = small_brows > 0;
  w.frame_skin &= ~small_brows;
  w.frame_cover &= ~small_brows;
  const int r = std::max(1, int(std::lround(kBrowLeftReach * unit * w.scale)));
  cv::Mat around_brows;
  cv::dilate(small_brows, around_brows,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  KeepLitSkin(&w.frame_skin, w.frame_skin & around_brows, w.frame, w.frame_colour);
  return frame_brows;
}

// seamlessClone of the face into the image over the alpha's support; false when empty.
bool PoissonClone(const cv::Mat& image, const cv::Mat& alpha, const cv::Rect& roi,
                  cv::Mat* synthesized) {
  // seamlessClone needs the mask clear of the source's border: pad by a few pixels.
  const int pad = 3;
  cv::Mat src, m;
  cv::copyMakeBorder(*synthesized, src, pad, pad, pad, pad, cv::BORDER_REPLICATE);
  cv::Mat clone_mask;
  cv::compare(alpha, 0, clone_mask, cv::CMP_GT);
  cv::copyMakeBorder(clone_mask, m, pad, pad, pad, pad, cv::BORDER_CONSTANT, 0);
  const cv::Rect box = cv::boundingRect(m);
  if (box.empty()) return false;
  const cv::Point centre(roi.x - pad + box.x + box.width / 2, roi.y - pad + box.y + box.height / 2);
  cv::Mat blended;
  cv::seamlessClone(src(box), image, m(box), centre, blended, cv::NORMAL_CLONE);
  *synthesized = blended(roi).clone();
  return true;
}

// One channel of 16 pixels blended: a * s + (1 - a) * d.
cv::v_uint8x16 Blend16(const cv::v_float32x4 (&a)[4], const cv::v_uint8x16& s,
                       const cv::v_uint8x16& d) {
  cv::v_float32x4 sf[4], df[4];
  ToFloats(s, sf);
  ToFloats(d, df);
  const cv::v_float32x4 one = cv::v_setall_f32(1.f);
  for (int q = 0; q < 4; ++q) sf[q] = a[q] * sf[q] + (one - a[q]) * df[q];
  return FromFloats(sf);
}

// target = alpha * face + (1 - alpha) * target (alpha is 0 outside the mask, where this
// leaves the target as it is), 16 pixels at a time.
void BlendInto(cv::Mat& target, const cv::Mat& synthesized, const cv::Mat& alpha) {
  for (int y = 0; y < target.rows; ++y) {
    const float* a = alpha.ptr<float>(y);
    const uchar* s = synthesized.ptr<uchar>(y);
    uchar* d = target.ptr<uchar>(y);
    int x = 0;
    for (; x + 16 <= target.cols; x += 16) {
      const cv::v_float32x4 w[4] = {cv::v_load(a + x), cv::v_load(a + x + 4), cv::v_load(a + x + 8),
                                    cv::v_load(a + x + 12)};
      cv::v_uint8x16 sb, sg, sr, db, dg, dr;
      cv::v_load_deinterleave(s + 3 * x, sb, sg, sr);
      cv::v_load_deinterleave(d + 3 * x, db, dg, dr);
      cv::v_store_interleave(d + 3 * x, Blend16(w, sb, db), Blend16(w, sg, dg), Blend16(w, sr, dr));
    }
    for (; x < target.cols; ++x)
      for (int c = 0; c < 3; ++c)
        d[3 * x + c] = cv::saturate_cast<uchar>(a[x] * s[3 * x + c] + (1.f - a[x]) * d[3 * x + c]);
  }
}

}  // namespace

cv::Rect CompositeReads(const SynthesizedFace& face, const Points& performer,
                        const FaceLayout& layout, cv::Size image) {
  const cv::Rect bounds(0, 0, image.width, image.height);
  if (face.roi.empty() || face.points.empty()) return {};
  // The face's box (and a pixel or two about it, for Poisson blending's border).
  cv::Rect reads = (face.roi - cv::Point(2, 2) + cv::Size(4, 4)) & bounds;
  if (layout.has_features() && !performer.empty()) {
    const double unit = FaceUnit(face.points, layout);
    reads |= BrowsSearchArea(PerformerFace(face, performer, layout, unit), layout, unit, bounds);
  }
  return reads;
}

CompositeResult CompositeFace(cv::Mat& image, const SynthesizedFace& face, const Points& performer,
                              const FaceLayout& layout, const CompositeOptions& options,
                              double opacity, CompositeState* state) {
  CompositeResult result;
  if (face.roi.empty() || opacity <= 0 || face.points.empty()) return result;
  const cv::Rect roi = face.roi & cv::Rect(0, 0, image.cols, image.rows);
  if (roi.empty()) return result;
  const cv::Rect local(roi.x - face.roi.x, roi.y - face.roi.y, roi.width, roi.height);
  const double unit = FaceUnit(face.points, layout);
  cv::Mat mask, textured;
  cv::Mat alpha = FaceAlpha(face, roi, local, unit, options, &mask, &textured);
  if (alpha.empty()) return result;

  cv::Mat frame_brows;  // the performer's brows as the frame shows them, when looked for
  std::optional<SkinColour> frame_skin_colour;
  CompositeState scratch;
  if (!state) state = &scratch;
  const bool primed = state->primed;
  cv::Mat target = image(roi);
  cv::Mat synthesized = face.bgr(local);
  const Points theirs = PerformerFace(face, performer, layout, unit);
  if (options.color_correct || options.match_grain || options.occlusion) {
    FaceAndFrame s =
        SkinAtWorkScale(synthesized, target, face, theirs, textured, layout, roi, unit, options);
    if (s.found) {
      if (layout.has_features() && !performer.empty() && s.usable) {
        frame_skin_colour = s.w.frame_colour;
        frame_brows = SetFrameBrowsApart(image, theirs, layout, roi, unit, &s);
      }
      if (options.color_correct && s.usable)
        synthesized = ApplyTone(synthesized, Tone(s.w, unit, options, state, primed), s.factor);
      if (options.match_grain) {
        if (synthesized.datastart == face.bgr.datastart) synthesized = synthesized.clone();
        MatchGrain(synthesized, target, CheekMask(face.points, layout, roi, s.face_sure),
                   CheekMask(theirs, layout, roi, s.frame_sure), options, state, primed,
                   static_cast<uint64_t>(roi.x * 7919 + roi.y * 104729 + state->grain * 1e3));
      }
      if (options.occlusion && layout.has_features() && s.usable) {
        // The performer's: what covers their skin stays in front. The subject's: what covers
        // the photo's forehead (hair) is not pasted; below the brows, what is dark or not of
        // skin colour is the subject's own (a beard, a moustache, glasses), and stays.
        const double u = unit * s.w.scale;
        cv::Mat cover = cv::max(Occlusion(s.w.frame, s.w.frame_cover, s.w.frame_colour, u),
                                Occlusion(s.w.face, s.w.face_band, s.w.face_colour, u));
        alpha = alpha.mul(1.0 - Upscaled(cover, s.factor, roi.size()));
      }
      state->primed = true;
    }
  }
  if (options.mode == BlendMode::kPoisson && !PoissonClone(image, alpha, roi, &synthesized))
    return result;
  if (layout.has_features() && !performer.empty() && opacity >= 1)
    EraseUncoveredBrows(target, theirs, frame_brows, layout, roi, alpha, mask, unit,
                        frame_skin_colour ? &*frame_skin_colour : nullptr);
  if (opacity != 1) alpha *= opacity;
  BlendInto(target, synthesized, alpha);
  result.roi = roi;
  result.alpha = alpha;
  return result;
}

}  // namespace retarget
