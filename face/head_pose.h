// Head angles (docs/conventions.md). Head frame: x to image right, y to image down, z away from
// the camera when the subject faces it (the nose tip has negative z). Angles in degrees,
// defined by their effect on a frontal face: positive yaw moves the nose tip toward image
// right, positive pitch moves it toward image top (chin up), positive roll turns the face
// clockwise in the image. R = R_roll * R_yaw * R_pitch; camera point = R * head point.
#pragma once

#include <opencv2/core.hpp>

namespace retarget {

struct HeadAngles {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
};

cv::Matx33d RotationFromAngles(const HeadAngles& a);
// The angles of a rotation (yaw in [-90, 90]).
HeadAngles AnglesFromRotation(const cv::Matx33d& r);
// The angle of the rotation r1^T r2, in degrees (how far apart two orientations are).
double AngleBetween(const cv::Matx33d& r1, const cv::Matx33d& r2);

}  // namespace retarget
