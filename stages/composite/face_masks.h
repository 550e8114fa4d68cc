// The face's parts as masks and measures: its outline, its size, which way is up, the skin
// areas without eyes, brows, lips and nostrils, and the cheeks.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "face/face_layout.h"
#include "face/points.h"

namespace retarget::composite {

// The eyes' surround that is never skin nor cover, an ellipse about each eye in its widths:
// along it 1.7 (past each corner by a third of the width), across it 0.9.
constexpr double kSurroundAlong = 1.7, kSurroundAcross = 0.9;

std::vector<cv::Point> Polygon(const Points& points, const std::vector<int>& idx, cv::Point2d at);

cv::Mat OutlineMask(const Points& points, const std::vector<int>& outline, const cv::Rect& roi);

// The face's size: the eyes' distance, or (without features) half the points' box.
double FaceUnit(const Points& p, const FaceLayout& l);

// Up the face: the eye line turned a quarter left (y points down), unit length.
cv::Point2d FaceUp(const Points& p, const FaceLayout& l);

// The brows' point indices, each outer to inner: the image-left brow, then the other.
std::array<std::vector<int>, 2> BrowsOf(const FaceLayout& l);

// The box around `points` grown by `reach` each way, within `bounds`.
cv::Rect Around(const Points& points, int reach, const cv::Rect& bounds);

// The performer's points with a forehead band above the brows, the way the drawn face has
// one: each brow point moved up (perpendicular to the eye line) by half the eyes' distance.
Points WithForehead(const Points& p, const FaceLayout& l, double unit);

// The cheeks, where skin is smoothest: what its sharpness and grain are judged on. The
// cheeks' polygons drawn two thirds their size about their middles: clear of the jaw's edge
// (hair, background) and of the nose's and eyes' lines.
cv::Mat CheekMask(const Points& p, const FaceLayout& l, const cv::Rect& roi, const cv::Mat& skin);

// Skin: inside the outline (and `also`, when given), without the eyes, brows, lips and
// nostrils of `p` (their colours are not the skin's), and a little in from the edge.
cv::Mat SkinMask(const Points& p, const std::vector<int>& outline, const FaceLayout& l,
                 const cv::Rect& roi, double unit, const cv::Mat& also = {});

}  // namespace retarget::composite
