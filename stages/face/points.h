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

}  // namespace retarget
