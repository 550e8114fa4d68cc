#include "stages/composite/face_masks.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace retarget::composite {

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

double FaceUnit(const Points& p, const FaceLayout& l) {
  if (l.has_features()) return std::max(1.0, EyeDistance(p, l));
  const cv::Rect2d box = KnownBounds(p);
  return std::max(1.0, 0.5 * std::max(box.width, box.height));
}

cv::Point2d FaceUp(const Points& p, const FaceLayout& l) {
  const cv::Point2d a = Centroid(p, l.eyes[0]), b = Centroid(p, l.eyes[1]);
  const cv::Point2d axis = (b - a) * (1.0 / std::max(1e-9, cv::norm(b - a)));
  return {axis.y, -axis.x};
}

std::array<std::vector<int>, 2> BrowsOf(const FaceLayout& l) {
  const auto half = l.brows.begin() + static_cast<long>(l.brows.size() / 2);
  return {std::vector<int>(l.brows.begin(), half), std::vector<int>(half, l.brows.end())};
}

cv::Rect Around(const Points& points, int reach, const cv::Rect& bounds) {
  const cv::Rect2d box = KnownBounds(points);
  return cv::Rect(int(box.x) - reach, int(box.y) - reach, int(box.width) + 2 * reach,
                  int(box.height) + 2 * reach) &
         bounds;
}

Points WithForehead(const Points& p, const FaceLayout& l, double unit) {
  Points out = p;
  const cv::Point2d up = FaceUp(p, l);
  for (int k : l.brows) out.push_back(p[k] + up * (0.5 * unit));
  return out;
}

cv::Mat SkinMask(const Points& p, const std::vector<int>& outline, const FaceLayout& l,
                 const cv::Rect& roi, double unit, const cv::Mat& also) {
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
                  cv::RotatedRect(0.5 * (a + b),
                                  cv::Size2d(kSurroundAlong * width, kSurroundAcross * width),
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

}  // namespace retarget::composite
