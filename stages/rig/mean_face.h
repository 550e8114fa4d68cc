// A coarse mean 3-D face in the ibug68 markup, in millimetres in the head frame
// (docs/conventions.md: x to image right, y down, z away from the camera, nose tip forward). It is
// the prior where the rig's photos alone cannot fix the 3-D shape (two distinct poses leave the
// depth scale free) and the default control points of an ibug68 rig.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "face/head_pose.h"
#include "face/points.h"

namespace retarget {

const std::vector<cv::Point3d>& Ibug68MeanFace();

// The mean face's RMS depth over its RMS spread across, seen from the front: the depth a rig
// of two distinct poses is assumed to have (they cannot fix it).
double TypicalFaceDepthRatio();

// The head's rotation (camera = rotation * head) that the mean face, seen by the scaled
// orthographic camera fitting the nose and the eyes' corners among the 68 points (unknown
// ones skipped; all the points when fewer than six of those are known), gives; none when no
// camera fits. And the same as angles.
std::optional<cv::Matx33d> MeanFaceRotation(const Points& points);
std::optional<HeadAngles> MeanFaceAngles(const Points& points);

// How far the surface at each of the 68 points faces the camera, for a head seen through
// `rotation` (camera = rotation * head): minus the camera z of the jaw line's outward normal
// (horizontal, across the line), 1 for the inner points. The jaw's surface turns sideways: at
// 0 a jaw point lies on the face's outline, below 0 behind the face.
std::vector<double> FacingCamera(const cv::Matx33d& rotation);

// What the mean face fitted to a tracker's 68 points says of them, from one fit: the head's
// angles, and each point's trust (its confidence, lowered as its surface turns toward the
// outline, to a tenth at it, and whether it is hidden behind it). None when no camera fits.
struct MeanFacePose {
  HeadAngles angles;
  PointTrust trust;
};
std::optional<MeanFacePose> FitMeanFace(const Points& points);

// FitMeanFace's trust; empty when no camera fits the points.
PointTrust PoseTrust(const Points& points);

}  // namespace retarget
