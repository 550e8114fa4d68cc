// Face points: the N landmarks of a face in one image, in pixels (x right, y down, pixel
// centres at integers). A coordinate that is not known is NaN.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace retarget {

using Points = std::vector<cv::Point2d>;

bool IsKnown(const cv::Point2d& p);
int CountKnown(const Points& points);

// The bounding box of the known points (x0, y0 to x1, y1; empty when none is known).
cv::Rect2d KnownBounds(const Points& points);

// The points of `all` at `idx`, in that order.
Points PickPoints(const Points& all, const std::vector<int>& idx);

// How far each of a face's points is to be trusted (empty: every point fully, none hidden).
// Hidden: behind the face's outline (a turned head's far jaw line), where the image shows,
// and a tracker marks, the outline instead.
struct PointTrust {
  std::vector<float> confidence;  // per point, 0..1
  std::vector<bool> hidden;       // per point

  bool empty() const { return confidence.empty(); }
  double Of(size_t k) const { return k < confidence.size() ? confidence[k] : 1.0; }
  bool IsHidden(size_t k) const { return k < hidden.size() && hidden[k]; }
};

}  // namespace retarget
