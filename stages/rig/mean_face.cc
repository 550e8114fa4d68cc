#include "stages/rig/mean_face.h"

#include <algorithm>

#include "base/error.h"
#include "stages/rig/factorization.h"

namespace retarget {
namespace {

// A jaw point facing the camera less than this (see FacingCamera) is on its way behind the
// outline: its confidence falls to kHiddenConfidence at the outline. (0.3: about 17 degrees
// of turn before it; a frontal face's jaw ends face the camera by 0.5.)
constexpr double kFacingTrusted = 0.3;
constexpr float kHiddenConfidence = 0.1f;

// The points the head's rotation is read from: the nose and the eyes' corners, which neither
// the expression nor the turn moves over the face. The jaw's outline does slide (it is marked
// where the face's edge is, not at fixed places on it) and pulls a fit to all 68 points
// toward the front: on the generated head's true points such a fit reads a yaw of 45 degrees
// as 16, and 65 as 32.
constexpr int kRotationPoints[] = {27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};

}  // namespace

const std::vector<cv::Point3d>& Ibug68MeanFace() {
  static const std::vector<cv::Point3d> face = [] {
    std::vector<cv::Point3d> p(68);
    // Jaw 0..16: from the image-left ear round the chin to the image-right ear.
    for (int i = 0; i <= 16; ++i) {
      const double phi = M_PI * i / 16.0;
      const double s = std::sin(phi);
      p[i] = {-68.0 * std::cos(phi) * (1.0 - 0.12 * s * s), -25.0 + 100.0 * s, 70.0 - 72.0 * s * s};
    }
    const cv::Point3d brow[5] = {
        {-58, -45, 28}, {-47, -53, 15}, {-35, -56, 7}, {-23, -55, 2}, {-12, -50, 0}};
    for (int i = 0; i < 5; ++i) {
      p[17 + i] = brow[i];
      p[26 - i] = {-brow[i].x, brow[i].y, brow[i].z};
    }
    p[27] = {0, -38, -3};
    p[28] = {0, -26, -11};
    p[29] = {0, -14, -19};
    p[30] = {0, -2, -28};
    const cv::Point3d base[3] = {{-15, 10, -8}, {-8, 13, -13}, {0, 15, -16}};
    for (int i = 0; i < 3; ++i) {
      p[31 + i] = base[i];
      p[35 - i] = {-base[i].x, base[i].y, base[i].z};
    }
    // Eyes: 36..41 image left (outer corner 36, inner 39), 42..47 mirrored (inner 42, outer 45).
    const cv::Point3d eye[6] = {{-45, -36, 20}, {-37, -41, 14}, {-27, -41, 13},
                                {-18, -35, 12}, {-27, -32, 13}, {-37, -32, 14}};
    const int mirror_eye[6] = {45, 44, 43, 42, 47, 46};
    for (int i = 0; i < 6; ++i) {
      p[36 + i] = eye[i];
      p[mirror_eye[i]] = {-eye[i].x, eye[i].y, eye[i].z};
    }
    // Outer lips 48..59 (corners 48, 54), inner lips 60..67 (corners 60, 64).
    p[48] = {-25, 40, 5};
    p[49] = {-16, 34, -4};
    p[50] = {-7, 31, -9};
    p[51] = {0, 32, -10};
    p[52] = {7, 31, -9};
    p[53] = {16, 34, -4};
    p[54] = {25, 40, 5};
    p[55] = {16, 47, -3};
    p[56] = {7, 50, -7};
    p[57] = {0, 51, -8};
    p[58] = {-7, 50, -7};
    p[59] = {-16, 47, -3};
    p[60] = {-21, 40, 3};
    p[61] = {-8, 37, -6};
    p[62] = {0, 37, -7};
    p[63] = {8, 37, -6};
    p[64] = {21, 40, 3};
    p[65] = {8, 42, -6};
    p[66] = {0, 43, -7};
    p[67] = {-8, 42, -6};
    return p;
  }();
  return face;
}

double TypicalFaceDepthRatio() { return DepthRatio(Ibug68MeanFace()); }

std::optional<cv::Matx33d> MeanFaceRotation(const Points& points) {
  Points fixed(points.size(), cv::Point2d(NAN, NAN));
  int known = 0;
  for (const int k : kRotationPoints)
    if (k < int(points.size()) && IsKnown(points[k])) fixed[k] = points[k], ++known;
  try {
    // Too few of them known (the flow lost them): all the points there are.
    return FitOrthoCamera(Ibug68MeanFace(), known >= 6 ? fixed : points).rotation;
  } catch (const RunError&) {
    return std::nullopt;
  }
}

std::optional<HeadAngles> MeanFaceAngles(const Points& points) {
  const auto rotation = MeanFaceRotation(points);
  if (!rotation) return std::nullopt;
  return AnglesFromRotation(*rotation);
}

std::vector<double> FacingCamera(const cv::Matx33d& rotation) {
  const auto& face = Ibug68MeanFace();
  std::vector<double> facing(face.size(), 1.0);
  for (int k = 0; k <= 16; ++k) {
    // The line's horizontal direction here, from its neighbours (one-sided at its ends).
    const cv::Point3d along = face[std::min(k + 1, 16)] - face[std::max(k - 1, 0)];
    // Outward: to image left on the left half, to the camera (-z) at the chin.
    cv::Vec3d normal(along.z, 0, -along.x);
    normal /= cv::norm(normal);
    facing[k] = -(rotation * normal)[2];
  }
  return facing;
}

std::optional<MeanFacePose> FitMeanFace(const Points& points) {
  if (points.size() != Ibug68MeanFace().size()) return std::nullopt;
  const auto rotation = MeanFaceRotation(points);
  if (!rotation) return std::nullopt;
  MeanFacePose pose;
  pose.angles = AnglesFromRotation(*rotation);
  const std::vector<double> facing = FacingCamera(*rotation);
  for (size_t k = 0; k < points.size(); ++k) {
    const double seen = std::clamp(facing[k] / kFacingTrusted, 0.0, 1.0);
    pose.trust.confidence.push_back(kHiddenConfidence + (1 - kHiddenConfidence) * float(seen));
    pose.trust.hidden.push_back(facing[k] < 0);
  }
  return pose;
}

PointTrust PoseTrust(const Points& points) {
  const auto pose = FitMeanFace(points);
  return pose ? pose->trust : PointTrust{};
}

}  // namespace retarget
