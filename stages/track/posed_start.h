// Where the landmark predictor starts on a face: the box it was trained on, placed from points
// (a track's, or a posed mean face's), and the mean face posed by the five points a CNN face
// detector marks, so that a turned face is not started frontal. Pure: no models.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <optional>

#include "face/points.h"

namespace retarget {

// Where the face is and how large, for seeding the predictor: with 68 points, from the eyes
// and nose alone, which the optical flow follows on the skin's texture and no expression
// moves (the jaw's outline slides over the skin as the head turns, and the flow drifts
// there; the brows, mouth and chin would move the seed, and so the predictor's reading, with
// the expression). The size is the mean face's scale in the image, which turning the head
// leaves alone (the eyes' width would shrink with the yaw); for other schemes, the box.
struct FaceFrame {
  cv::Point2d centre;
  double size = 1;
};
FaceFrame FaceFrameOf(const Points& points);

// A square box around the points' extent.
cv::Rect BoxOf(const Points& points);

// The detector's box relative to the face's frame: centre offset x, y and side, in units of
// the frame's size. As dlib's detector draws it on real photos; a track learns its own.
inline const cv::Vec3d kPhotoBoxRelation{0, 0.17, 1.64};

// The predictor's box for these points, placed by `relation`.
cv::Rect SeedBoxOf(const Points& points, const cv::Vec3d& relation);

// The mean face's 68 points posed by the five points a face detector gives (the image-left
// eye's and the image-right eye's centres, the nose's tip, the mouth's corners); none when no
// camera fits them.
std::optional<Points> PosedMeanFace(const std::array<cv::Point2d, 5>& marks);

// The largest distance of 68 points' five features from a detector's five points, over the
// marks' eyes' distance.
double MarksDisagreement(const Points& points, const std::array<cv::Point2d, 5>& marks);

// 68 points are kept as the face the five points mark only this near them (the marks
// themselves are within 0.4 on small real faces, cnn_face_detector_test.cc).
inline constexpr double kMarksAgreement = 0.5;

}  // namespace retarget
