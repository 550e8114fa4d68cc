// A coarse mean 3-D face in the ibug68 markup, in millimetres in the head frame
// (docs/conventions.md: x to image right, y down, z away from the camera, nose tip forward). It is
// the prior where the rig's photos alone cannot fix the 3-D shape (two distinct poses leave the
// depth scale free) and the default control points of an ibug68 rig.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "stages/face/head_pose.h"
#include "stages/face/points.h"

namespace retarget {

const std::vector<cv::Point3d>& Ibug68MeanFace();

// The mean face's RMS depth over its RMS spread across, seen from the front: the depth a rig
// of two distinct poses is assumed to have (they cannot fix it).
double TypicalFaceDepthRatio();

// The head's angles that the mean face, seen by the scaled orthographic camera fitting the
// 68 points (unknown ones skipped), gives; none when no camera fits.
std::optional<HeadAngles> MeanFaceAngles(const Points& points);

}  // namespace retarget
