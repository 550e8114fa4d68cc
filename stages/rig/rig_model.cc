#include "stages/rig/rig_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "stages/rig/mean_face.h"

namespace retarget {

const char* ToString(OrientationSource source) {
  switch (source) {
    case OrientationSource::kControlPoints:
      return "control points";
    case OrientationSource::kFactorization:
      return "factorization";
    case OrientationSource::kMeanFace:
      return "mean face";
    case OrientationSource::kTwoViews:
      return "two views, depth assumed";
  }
  return "?";
}

cv::Point3d PointNearestToRays(const std::vector<OrthoCamera>& cameras,
                               const std::vector<cv::Point2d>& image, double fallback_depth) {
  std::vector<double> rows;  // a 3 coefficients + rhs per equation
  for (size_t f = 0; f < cameras.size(); ++f) {
    if (!IsKnown(image[f])) continue;
    const OrthoCamera& c = cameras[f];
    for (int axis = 0; axis < 2; ++axis) {
      rows.push_back(c.scale * c.rotation(axis, 0));
      rows.push_back(c.scale * c.rotation(axis, 1));
      rows.push_back(c.scale * c.rotation(axis, 2));
      rows.push_back((axis == 0 ? image[f].x - c.centre.x : image[f].y - c.centre.y));
    }
  }
  const int m = static_cast<int>(rows.size() / 4);
  const bool fix_z = std::isfinite(fallback_depth);
  const int unknowns = fix_z ? 2 : 3;
  cv::Mat a(m, unknowns, CV_64F), b(m, 1, CV_64F);
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < unknowns; ++j) a.at<double>(r, j) = rows[4 * r + j];
    b.at<double>(r) = rows[4 * r + 3] - (fix_z ? rows[4 * r + 2] * fallback_depth : 0.0);
  }
  cv::Mat x;
  cv::solve(a, b, x, cv::DECOMP_SVD);
  return {x.at<double>(0), x.at<double>(1), fix_z ? fallback_depth : x.at<double>(2)};
}

namespace {

std::vector<cv::Point3d> Pick(const std::vector<cv::Point3d>& all, const std::vector<int>& idx) {
  std::vector<cv::Point3d> out;
  for (int i : idx) out.push_back(all[i]);
  return out;
}

// Cameras from the factorization, expressed in the head frame defined by `frame`: the head
// point X maps to factorization point F with F = s R X + t for the similarity that aligns the
// factorization's shape to the reference shape (mean face or the shape itself).
std::vector<OrthoCamera> CamerasFromFactorization(const Factorization& f,
                                                  const Similarity3& to_head) {
  // Factorization: image = scale_f * R_f * F + centre_f, F in the factorization frame.
  // Head:          X = s R F + t  =>  F = R^T (X - t) / s.
  std::vector<OrthoCamera> cameras;
  for (size_t i = 0; i < f.rotations.size(); ++i) {
    OrthoCamera c;
    c.rotation = f.rotations[i] * to_head.rotation.t();
    c.scale = f.scales[i] / to_head.scale;
    const cv::Vec3d shift = c.rotation * to_head.translation;
    c.centre = f.centres[i] - cv::Point2d(c.scale * shift[0], c.scale * shift[1]);
    cameras.push_back(c);
  }
  return cameras;
}

}  // namespace

namespace {

// The head frame of a custom scheme's factorization: that of the middle photo (smallest
// total angle to the others).
Similarity3 MiddlePhotoFrame(const Factorization& f) {
  const size_t n = f.rotations.size();
  size_t middle = 0;
  double best = 1e300;
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (size_t j = 0; j < n; ++j) sum += AngleBetween(f.rotations[i], f.rotations[j]);
    if (sum < best) best = sum, middle = i;
  }
  Similarity3 frame;
  frame.rotation = f.rotations[middle];
  return frame;
}

// An ibug68 factorization in the mean face's head frame; the depth mirror too is tried and
// the better fit kept.
std::vector<OrthoCamera> MeanFaceFrameCameras(const Factorization& f, const Rig& rig) {
  const auto prior = Pick(Ibug68MeanFace(), rig.rigid_points);
  const Similarity3 to_head = AlignSimilarity(f.shape, prior);
  std::vector<cv::Point3d> mirrored = f.shape;
  for (auto& p : mirrored) p.z = -p.z;
  const Similarity3 flipped = AlignSimilarity(mirrored, prior);
  if (flipped.residual >= to_head.residual) return CamerasFromFactorization(f, to_head);
  Factorization g = f;
  const cv::Matx33d d(1, 0, 0, 0, 1, 0, 0, 0, -1);
  for (auto& r : g.rotations) r = d * r * d;
  g.shape = mirrored;  // (D R D)(D F) projects like R F: the images are unchanged
  return CamerasFromFactorization(g, flipped);
}

// Every photo's camera fitting the mean face to its rigid points.
std::vector<OrthoCamera> MeanFaceCameras(const Rig& rig) {
  const auto prior = Pick(Ibug68MeanFace(), rig.rigid_points);
  std::vector<OrthoCamera> cameras;
  for (const auto& photo : rig.photos)
    cameras.push_back(FitOrthoCamera(prior, PickPoints(photo.points, rig.rigid_points)));
  return cameras;
}

// Photos of one head a few degrees apart fix its depth no better than the tracker's noise:
// their rays meet at a glancing angle (a pixel's error is a depth error of 1 / sin(angle)).
constexpr double kMinPoseSpreadDeg = 10;

// The largest angle between two photos' rotations, in degrees.
double PoseSpreadDeg(const std::vector<cv::Matx33d>& rotations) {
  double widest = 0;
  for (size_t i = 0; i < rotations.size(); ++i)
    for (size_t j = i + 1; j < rotations.size(); ++j) {
      const cv::Matx33d r = rotations[i] * rotations[j].t();
      const double c = std::clamp((cv::trace(r) - 1) / 2, -1.0, 1.0);
      widest = std::max(widest, std::acos(c) * 180 / CV_PI);
    }
  return widest;
}

// Step 1: every photo's camera, and where the angles come from.
void PrepareCameras(const Rig& rig, RigModel* model) {
  const bool ibug = rig.scheme == PointScheme::kIbug68;
  if (rig.control_points) {
    model->orientation_source = OrientationSource::kControlPoints;
    for (const auto& photo : rig.photos) {
      try {
        model->cameras.push_back(FitOrthoCamera(
            rig.control_points->xyz, PickPoints(photo.points, rig.control_points->indices)));
      } catch (const RunError& e) {
        throw ConfigError(rig.yaml_path() + ": control_points: " + e.what());
      }
    }
    return;
  }
  if (ibug && rig.photos.size() == 1) {
    // One photo: its camera from the mean face, which gives the shape its depth.
    model->orientation_source = OrientationSource::kMeanFace;
    model->cameras = MeanFaceCameras(rig);
    return;
  }
  std::vector<Points> rigid;
  for (const auto& photo : rig.photos) rigid.push_back(PickPoints(photo.points, rig.rigid_points));
  // One pose fixes nothing (ibug68 leans on the mean face instead).
  if (!ibug && PoseBasis(rigid).conditioning() < kMinPoseConditioning)
    throw ConfigError(rig.yaml_path() +
                      ": the photos show the rigid points in one pose only, which fixes no "
                      "3-D shape: add a photo of the head turned, or control_points");
  FactorizationOptions options;
  if (!ibug) options.assumed_depth_ratio = TypicalFaceDepthRatio();
  const Factorization f = Factorize(rigid, options);
  // How far apart the photos' poses are, each as the mean face fitted to it says (the
  // factorization's own rotations are noise where the poses barely differ).
  std::vector<OrthoCamera> mean_face = ibug ? MeanFaceCameras(rig) : std::vector<OrthoCamera>{};
  std::vector<cv::Matx33d> rotations;
  for (const auto& c : mean_face) rotations.push_back(c.rotation);
  const double spread = PoseSpreadDeg(rotations);
  if (f.determined && ibug && spread < kMinPoseSpreadDeg) {
    model->orientation_source = OrientationSource::kMeanFace;
    model->cameras = mean_face;
    model->depth_from_mean_face = true;
    model->warnings.push_back(fmt::format(
        "the rig's photos are all in nearly one pose (at most {:.0f} degrees apart), which does "
        "not fix the 3-D shape: depth and head angles come from a mean face and are approximate "
        "(a photo with the head turned 15 degrees or more makes them exact)",
        spread));
  } else if (f.determined) {
    model->orientation_source = OrientationSource::kFactorization;
    model->cameras =
        ibug ? MeanFaceFrameCameras(f, rig) : CamerasFromFactorization(f, MiddlePhotoFrame(f));
  } else if (ibug) {
    model->orientation_source = OrientationSource::kMeanFace;
    model->cameras = mean_face;
    model->warnings.push_back(
        "the rig's photos show only two distinct poses, which do not fix the 3-D shape: head "
        "angles come from a mean face and are approximate (a photo in a third pose, or "
        "control_points, makes them exact)");
  } else {
    // Custom scheme, two distinct poses: no mean face to lean on. The head frame halfway
    // between the photos; depth as a typical face's.
    model->orientation_source = OrientationSource::kTwoViews;
    Similarity3 frame;
    frame.rotation = MeanRotation(f.rotations);
    model->cameras = CamerasFromFactorization(f, frame);
    model->warnings.push_back(
        "the rig's photos show only two distinct poses, which do not fix the 3-D shape: its "
        "depth is taken as a typical face's, so head angles are approximate; texture blends by "
        "the photos' own views, and what needs angles (render --yaw/--pitch/--roll, warnings "
        "about poses beyond the rig's) needs a third pose or control_points");
  }
}

// Step 2: the 3-D shape of every point per expression, triangulated from its photos'
// cameras; a one-photo expression borrows its depth from the first multi-photo one. Returns
// that expression (-1: none).
int PrepareShapes(const Rig& rig, RigModel* model) {
  const int n_expr = static_cast<int>(rig.expressions.size());
  model->shapes.assign(n_expr, std::vector<cv::Point3d>(rig.n_points));
  std::vector<int> order;  // multi-photo expressions first: one-photo ones borrow their depth
  for (int e = 0; e < n_expr; ++e)
    if (rig.PhotosOf(e).size() > 1) order.push_back(e);
  const int depth_source = order.empty() ? -1 : order.front();
  for (int e = 0; e < n_expr; ++e)
    if (rig.PhotosOf(e).size() == 1) order.push_back(e);
  for (int e : order) {
    const auto photos = rig.PhotosOf(e);
    std::vector<OrthoCamera> cams;
    for (int i : photos) cams.push_back(model->cameras[i]);
    for (int k = 0; k < rig.n_points; ++k) {
      std::vector<cv::Point2d> image;
      for (int i : photos) image.push_back(rig.photos[i].points[k]);
      const double fallback =
          model->depth_from_mean_face ? Ibug68MeanFace()[k].z
          : photos.size() == 1
              ? (depth_source >= 0 ? model->shapes[depth_source][k].z : Ibug68MeanFace()[k].z)
              : NAN;
      model->shapes[e][k] = PointNearestToRays(cams, image, fallback);
    }
  }
  return depth_source;
}

// The RMS of the cameras on the rigid points, in pixels.
double ReprojectionPx(const Rig& rig, const RigModel& model) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < rig.photos.size(); ++i)
    for (int k : rig.rigid_points) {
      const cv::Point2d d = model.cameras[i].Project(model.shapes[rig.photos[i].expression][k]) -
                            rig.photos[i].points[k];
      sum += d.dot(d), ++count;
    }
  return std::sqrt(sum / std::max(1, count));
}

// A one-photo expression's second view: the camera most unlike its photo's; when every
// photo is in nearly its pose (one photo, or all frontal), its own camera turned aside, as
// far as a usual rig's side photos.
OrthoCamera VirtualViewCamera(const RigModel& model, int photo) {
  constexpr double kDistinctDeg = 10, kTurnDeg = 20;
  const OrthoCamera& own = model.cameras[photo];
  size_t other = 0;
  double farthest = -1;
  for (size_t i = 0; i < model.cameras.size(); ++i) {
    const double a = AngleBetween(model.cameras[i].rotation, own.rotation);
    if (a > farthest) farthest = a, other = i;
  }
  if (farthest >= kDistinctDeg) return model.cameras[other];
  OrthoCamera turned = own;
  turned.rotation = own.rotation * RotationFromAngles({kTurnDeg, 0, 0});
  return turned;
}

// Step 3: per expression, the pose basis of its photos; a one-photo expression gets a
// virtual view (VirtualViewCamera).
void PrepareBases(const Rig& rig, RigModel* model) {
  for (int e = 0; e < static_cast<int>(rig.expressions.size()); ++e) {
    const auto photos = rig.PhotosOf(e);
    std::vector<Points> views;
    for (int i : photos) views.push_back(rig.photos[i].points);
    if (photos.size() == 1) {
      Points virtual_view;
      const OrthoCamera other = VirtualViewCamera(*model, photos[0]);
      for (const auto& x : model->shapes[e]) virtual_view.push_back(other.Project(x));
      views.push_back(virtual_view);
    }
    model->bases.emplace_back(views);
  }
}

}  // namespace

RigModel PrepareRig(const Rig& rig) {
  RigModel model;
  PrepareCameras(rig, &model);
  for (const auto& c : model.cameras) model.angles.push_back(AnglesFromRotation(c.rotation));
  std::vector<double> scales;
  for (const auto& c : model.cameras) scales.push_back(c.scale);
  std::nth_element(scales.begin(), scales.begin() + scales.size() / 2, scales.end());
  model.median_scale = scales[scales.size() / 2];
  const int depth_source = PrepareShapes(rig, &model);
  model.reprojection_px = ReprojectionPx(rig, model);
  PrepareBases(rig, &model);
  // Step 4: control points for angle requests: the given ones, else the rigid points' 3-D.
  if (rig.control_points) {
    model.control_indices = rig.control_points->indices;
    model.control_xyz = rig.control_points->xyz;
  } else {
    model.control_indices = rig.rigid_points;
    model.control_xyz = Pick(model.shapes[std::max(0, depth_source)], rig.rigid_points);
  }
  return model;
}

}  // namespace retarget

namespace retarget {

std::vector<PoseCoefficients> FitPoses(const RigModel& model, const Points& target,
                                       const std::vector<double>& weights) {
  std::vector<PoseCoefficients> out;
  for (const auto& basis : model.bases) out.push_back(basis.Fit(target, weights));
  return out;
}

Points MixExpressions(const RigModel& model, const std::vector<PoseCoefficients>& poses,
                      const std::vector<double>& expression_weights) {
  const int n = model.bases.front().points();
  Points out(n, cv::Point2d(0, 0));
  for (size_t e = 0; e < model.bases.size(); ++e) {
    if (expression_weights[e] == 0) continue;
    const Points view = model.bases[e].Synthesize(poses[e]);
    for (int k = 0; k < n; ++k) out[k] += expression_weights[e] * view[k];
  }
  return out;
}

Points ControlPointsAt(const RigModel& model, int n_points, const HeadAngles& angles, double scale,
                       cv::Point2d centre) {
  OrthoCamera camera;
  camera.rotation = RotationFromAngles(angles);
  camera.scale = scale;
  camera.centre = centre;
  Points target(n_points, cv::Point2d(NAN, NAN));
  for (size_t i = 0; i < model.control_indices.size(); ++i)
    target[model.control_indices[i]] = camera.Project(model.control_xyz[i]);
  return target;
}

}  // namespace retarget
