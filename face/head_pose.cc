#include "face/head_pose.h"

#include <algorithm>
#include <cmath>

namespace retarget {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

cv::Matx33d RotationFromAngles(const HeadAngles& a) {
  const double cy = std::cos(a.yaw_deg * kDeg), sy = std::sin(a.yaw_deg * kDeg);
  const double cp = std::cos(a.pitch_deg * kDeg), sp = std::sin(a.pitch_deg * kDeg);
  const double cr = std::cos(a.roll_deg * kDeg), sr = std::sin(a.roll_deg * kDeg);
  const cv::Matx33d yaw(cy, 0, -sy, 0, 1, 0, sy, 0, cy);
  const cv::Matx33d pitch(1, 0, 0, 0, cp, sp, 0, -sp, cp);
  const cv::Matx33d roll(cr, -sr, 0, sr, cr, 0, 0, 0, 1);
  return roll * yaw * pitch;
}

HeadAngles AnglesFromRotation(const cv::Matx33d& r) {
  HeadAngles a;
  a.yaw_deg = std::asin(std::clamp(r(2, 0), -1.0, 1.0)) / kDeg;
  a.pitch_deg = std::atan2(-r(2, 1), r(2, 2)) / kDeg;
  a.roll_deg = std::atan2(r(1, 0), r(0, 0)) / kDeg;
  return a;
}

double AngleBetween(const cv::Matx33d& r1, const cv::Matx33d& r2) {
  const cv::Matx33d d = r1.t() * r2;
  const double c = std::clamp((d(0, 0) + d(1, 1) + d(2, 2) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDeg;
}

}  // namespace retarget
