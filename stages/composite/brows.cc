#include "stages/composite/brows.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "stages/composite/face_masks.h"
#include "stages/composite/tone.h"
#include "stages/composite/work_scale.h"

namespace retarget::composite {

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

bool LitSkin(const cv::Vec3f& p, const SkinColour& skin) {
  return p[0] >= skin.centre[0] - kFillDarkest * skin.spread[0];
}

bool BrowDark(const cv::Vec3f& p, const SkinColour& skin) {
  return (skin.centre[0] - p[0]) / skin.spread[0] > kBrowDarker;
}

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

cv::Rect BrowsSearchArea(const Points& p, const FaceLayout& l, double unit,
                         const cv::Rect& bounds) {
  const int reach = int(std::ceil((kBrowRunStart + kBrowRunLongest + kBrowSkinAbove) * unit)) + 2;
  return Around(PickPoints(p, l.brows), reach, bounds);
}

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

void EraseUncoveredBrows(cv::Mat& target, const Points& performer, const cv::Mat& seen,
                         const FaceLayout& l, const cv::Rect& roi, const cv::Mat& alpha,
                         const cv::Mat& inside, double unit, const SkinColour* skin,
                         const cv::Mat& kept) {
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
  uncovered &= inside(near);                          // nothing outside the face's outline changes
  if (!kept.empty()) uncovered &= kept(near) < 0.5f;  // a rim in front of a brow stays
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

}  // namespace retarget::composite
