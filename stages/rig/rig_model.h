// The rig prepared once, before frame 0: what render, fit, orient and synthesize use.
//
// - Orientation of every photo (camera = scaled orthographic): from control_points when the
//   rig gives them; else from the factorization of the rigid points of all photos, put in
//   the head frame of docs/conventions.md by aligning its shape to the mean face (ibug68) or to
//   the middle photo (custom); a rig with only two distinct poses leaves the factorization
//   undetermined, and then each photo's camera is fitted to the mean face's rigid points
//   (ibug68) or taken from the member of the two views' family whose depth is a typical
//   face's (custom), with a warning that angles are approximate.
// - The 3-D shape of every point per expression, triangulated from its photos' cameras (a
//   one-photo expression takes its depth from the first expression).
// - Per expression, the pose basis of its photos (paper eqs. 10-11); a one-photo expression
//   gets a second, virtual view: its 3-D shape seen from another photo's camera.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "face/head_pose.h"
#include "stages/rig/factorization.h"
#include "stages/rig/pose_basis.h"
#include "stages/rig/rig.h"

namespace retarget {

enum class OrientationSource { kControlPoints, kFactorization, kMeanFace, kTwoViews };
// Whether the rig's head angles are measured (control points, three or more poses) rather
// than leaned on a mean face or an assumed depth (two poses).
inline bool AnglesMeasured(OrientationSource s) {
  return s == OrientationSource::kControlPoints || s == OrientationSource::kFactorization;
}
// Whether the rig knows head angles at all, measured or from the mean face: rendering at
// angles and warnings about poses beyond the rig's need them. Two poses of a custom scheme
// give only an assumed depth, and so no angles to promise.
inline bool HasHeadAngles(OrientationSource s) { return s != OrientationSource::kTwoViews; }
const char* ToString(OrientationSource source);

struct RigModel {
  OrientationSource orientation_source = OrientationSource::kFactorization;
  std::vector<OrthoCamera> cameras;              // per photo
  std::vector<HeadAngles> angles;                // per photo
  std::vector<std::vector<cv::Point3d>> shapes;  // per expression: all N points, head frame
  std::vector<PoseBasis> bases;                  // per expression
  std::vector<int> control_indices;              // points with 3-D coordinates for angle requests
  std::vector<cv::Point3d> control_xyz;          // their coordinates (head frame)
  double median_scale = 1;                       // px per head unit over the photos
  double reprojection_px = 0;                    // RMS of the cameras on the rigid points
  // The photos are all in nearly one pose: every point's depth is the mean face's (their rays
  // meet at too glancing an angle to fix it).
  bool depth_from_mean_face = false;
  std::vector<std::string> warnings;
};

RigModel PrepareRig(const Rig& rig);

// Each expression's pose coefficients fitted to the known points of `target` ("specifying by
// a reference image", paper 3.1); `weights` per point (empty: all 1).
std::vector<PoseCoefficients> FitPoses(const RigModel& model, const Points& target,
                                       const std::vector<double>& weights = {});

// Paper eqs. 12-14: the expressions' views at their poses, mixed by `expression_weights`.
Points MixExpressions(const RigModel& model, const std::vector<PoseCoefficients>& poses,
                      const std::vector<double>& expression_weights);

// The control points rotated to `angles` and projected at `scale` around `centre`, as a
// target for FitPoses ("directly specifying the orientation", paper 3.1); others NaN.
Points ControlPointsAt(const RigModel& model, int n_points, const HeadAngles& angles, double scale,
                       cv::Point2d centre);

// The 3-D point nearest to the rays of `image` points seen by `cameras` (least squares);
// NaN image points are skipped. `fallback_depth`, when finite, fixes z (for a single view).
cv::Point3d PointNearestToRays(const std::vector<OrthoCamera>& cameras,
                               const std::vector<cv::Point2d>& image, double fallback_depth);

}  // namespace retarget
