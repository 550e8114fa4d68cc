#include "face/points.h"

#include <algorithm>
#include <cmath>

namespace retarget {

bool IsKnown(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

int CountKnown(const Points& points) {
  int n = 0;
  for (const auto& p : points) n += IsKnown(p);
  return n;
}

cv::Rect2d KnownBounds(const Points& points) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& p : points)
    if (IsKnown(p))
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x),
      y1 = std::max(y1, p.y);
  return x1 < x0 ? cv::Rect2d() : cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
}

Points PickPoints(const Points& all, const std::vector<int>& idx) {
  Points out;
  for (int i : idx) out.push_back(all[i]);
  return out;
}

}  // namespace retarget
