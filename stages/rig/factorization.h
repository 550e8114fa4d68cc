// Tomasi-Kanade factorization of the rig's rigid points (paper section 4.1) with the metric
// (orthonormality) upgrade, under scaled orthographic projection.
//
// The centred 2F x R measurement matrix of F photos and R rigid points has rank 3; its SVD
// gives motion M^ and shape S^ up to an invertible Q. Each photo's two rows must be
// orthogonal and of equal length after Q: linear constraints on the symmetric L = Q Q^T,
// determined (up to scale) by three or more photos in distinct poses. Two distinct poses
// leave a one-parameter family (the bas-relief ambiguity: depth trades against the angle
// between the views): then `determined` is false, and the caller brings 3-D knowledge
// (control points, a mean face) or an assumed depth ratio that picks one member. What remains
// is a rotation, fixed by expressing everything in the head frame of the reference photo (its
// rotation is I), and a mirror in depth, fixed by a point known to face the camera (z < 0,
// e.g. the nose tip) or else by the face bulging toward the camera (its middle nearer than
// its rim).
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

#include "stages/rig/pts_io.h"

namespace retarget {

struct Factorization {
  bool determined = false;             // false: fewer than 3 distinct poses
  bool depth_assumed = false;          // undetermined, one member picked by the depth ratio
  std::vector<cv::Matx33d> rotations;  // per photo: camera point = R * head point
  std::vector<double> scales;          // per photo: pixels per shape unit
  std::vector<cv::Point2d> centres;    // per photo: image position of the shape's centroid
  std::vector<cv::Point3d> shape;      // the rigid points in the head frame, centred
  double residual_px = 0;              // RMS reprojection error over all photos and points
};

struct FactorizationOptions {
  int reference_photo = 0;  // its camera frame becomes the head frame
  int forward_point = -1;   // index (within the rigid points) of a point with z < 0, or -1
  // With two distinct poses: the shape's RMS depth over its RMS spread across, seen from
  // halfway between the photos, that picks the member of the family (NaN: none is picked).
  double assumed_depth_ratio = NAN;
};

// A scaled orthographic camera: image point = scale * (R * X)[0..1] + centre.
struct OrthoCamera {
  cv::Matx33d rotation = cv::Matx33d::eye();
  double scale = 1;
  cv::Point2d centre;
  cv::Point2d Project(const cv::Point3d& x) const;
};

// The rotation whose first two rows are closest to a and b (their mean length is `scale`).
cv::Matx33d RotationFromRows(const cv::Vec3d& a, const cv::Vec3d& b, double* scale);

// A shape's RMS depth over its RMS spread across, seen through `view` (camera = view * head).
double DepthRatio(const std::vector<cv::Point3d>& points,
                  const cv::Matx33d& view = cv::Matx33d::eye());

// The rotation nearest to the mean of `rotations` (chordal mean): for two, halfway between.
cv::Matx33d MeanRotation(const std::vector<cv::Matx33d>& rotations);

// The affine camera that best maps 3-D points to their images, least squares: image =
// A (x, y, z, 1)'. Needs 4 or more known points not in one plane (RunError otherwise); NaN
// image points are skipped. `weights`: each point's in the least squares (empty: 1).
cv::Matx<double, 2, 4> FitAffineCamera(const std::vector<cv::Point3d>& world, const Points& image,
                                       const std::vector<double>& weights = {});
// That camera made orthonormal (scaled orthographic).
OrthoCamera FitOrthoCamera(const std::vector<cv::Point3d>& world, const Points& image,
                           const std::vector<double>& weights = {});

// dst ~ scale * R * src + t, least squares (Umeyama). `residual` gets the RMS distance.
struct Similarity3 {
  cv::Matx33d rotation = cv::Matx33d::eye();
  double scale = 1;
  cv::Vec3d translation;
  double residual = 0;
};
Similarity3 AlignSimilarity(const std::vector<cv::Point3d>& src,
                            const std::vector<cv::Point3d>& dst);

// `photos[f][k]`: rigid point k in photo f, all known. RunError with fewer than 2 photos or
// 4 points.
Factorization Factorize(const std::vector<Points>& photos, FactorizationOptions options = {});

}  // namespace retarget
