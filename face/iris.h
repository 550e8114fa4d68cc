// The iris inside an eye's contour, and where it sits in that eye (the gaze).
//
// Located by the gradient method of Timm and Barth (2011): the iris is a dark disc whose edge
// (the limbus) has gradients that point away from its centre, so the centre is the point whose
// directions to the strong gradients best align with them, weighed by darkness. Run on a crop
// of the eye turned level and scaled to a fixed width, so that pose, roll and face size fall
// out; the candidates and the gradients are kept inside the lids' contour (the lashes and the
// lids' edges are not the iris). The radius is where the gradient along the horizontal rays
// from the centre peaks (the lids cover the disc's top and bottom).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <optional>

#include "face/face_layout.h"
#include "face/points.h"

namespace retarget {

struct Iris {
  cv::Point2d centre{NAN, NAN};  // image px
  double radius = 0;             // image px
  double confidence = 0;         // 0..1: 0 where the lids cover it or nothing stands out
  bool found() const { return confidence > 0 && IsKnown(centre); }
};

// An eye's contour: the 6 points corner, upper lid (2), corner, lower lid (2), as ibug68's
// 36-41 and 42-47. `gray`: 8-bit, one channel.
Iris LocateIris(const cv::Mat& gray, const Points& contour);

// How open an eye is: the lids' mean distance over the corners' distance (~0.3 open, 0 shut).
double EyeOpenness(const Points& contour);

// Where a point sits in its eye: x along the corners' line (the contour's first corner 0, the
// other 1), y across it from that line (over the corners' distance, down the image positive).
// The inverse places such a position in another eye.
cv::Point2d GazeInEye(const cv::Point2d& point, const Points& contour);
cv::Point2d PointInEye(const cv::Point2d& gaze, const Points& contour);

// A face's gaze: where its found irises sit in their eyes (GazeInEye), weighed by their
// confidence; none when no iris is found or the layout has no eyes. Its confidence, the
// irises' largest, in `confidence` when given.
std::optional<cv::Point2d> FaceGaze(const std::array<Iris, 2>& irises, const Points& points,
                                    const FaceLayout& layout, double* confidence = nullptr);

// An eye whose lids read closing and that shows no iris is shut. A landmark tracker's lid
// points on a shut eye stay apart, on the lashes (half the opening at rest and more on real
// blinks), which alone would draw the subject's eye half open, the iris showing. The points
// with each such eye's upper lid moved onto its lower lid, as far as the readings are sure:
// closing from kClosingFrom to kClosingAt of the eye's `rest_openness` (EyeOpenness; NaN:
// unknown, the eye left), no iris in either eye from kSeenIris confidence down to none (eyes
// blink together; an iris missed in one eye while the other's shows is the finder's miss, and
// taken alone it drew winks that flickered on a squinting performer behind glasses), and the
// eye's `reliability` (0..1: how surely its iris is found while it is open; behind glasses'
// glare an iris may be missed in an open eye, and its absence says little; an unreliable
// eye's iris neither shuts its own eye nor keeps the other open).
inline constexpr double kClosingFrom = 0.8, kClosingAt = 0.6, kSeenIris = 0.3;
Points WithShutEyesClosed(const Points& points, const std::array<Iris, 2>& irises,
                          const FaceLayout& layout, const std::array<double, 2>& rest_openness,
                          const std::array<double, 2>& reliability);

// A closing upper lid is one fold of skin: its points close together. A landmark tracker
// on a closing eye often leaves one of them on the lashes, still open, while the other
// follows the lid down (d0's blinks: one point at 0.9 of the rest opening, its neighbour at
// 0.35), which draws the lid as a zigzag with the eye showing through. The points with each
// eye's upper lid points moved toward their lower partners as far as the most closed of them
// reads: not at all while that point is closed less than kTogetherFrom of the eye's
// `rest_openness` (an open eye's lid takes the shape of the gaze, its points apart), wholly
// from kTogetherAt on.
inline constexpr double kTogetherFrom = 0.3, kTogetherAt = 0.6;
Points WithLidsClosingTogether(const Points& points, const FaceLayout& layout,
                               const std::array<double, 2>& rest_openness);

// Learns, eye by eye, how surely the iris is found while the eye is open (its openness at
// least kOpenShare of its rest): the share of such frames with an iris at kSeenIris or more,
// as 0..1 from kUnreliableShare to kReliableShare; 0 until kOpenFramesToJudge open frames.
class IrisReliability {
 public:
  static constexpr double kOpenShare = 0.9, kUnreliableShare = 0.5, kReliableShare = 0.9;
  static constexpr int kOpenFramesToJudge = 10;
  void Add(const Points& points, const std::array<Iris, 2>& irises, const FaceLayout& layout,
           const std::array<double, 2>& rest_openness);
  std::array<double, 2> Of() const;

 private:
  std::array<int, 2> open_{0, 0}, seen_{0, 0};
};

}  // namespace retarget
