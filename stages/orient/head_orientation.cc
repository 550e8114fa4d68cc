#include "stages/orient/head_orientation.h"

#include "base/error.h"
#include "stages/rig/factorization.h"

namespace retarget {

Orientation OrientHead(const Rig& rig, const RigModel& model, const Points& points,
                       const std::vector<double>& expression_weights) {
  Orientation out;
  // The 3-D shape at this expression mix, and the orientation that best explains the
  // rigid points.
  std::vector<cv::Point3d> shape(rig.n_points, cv::Point3d(0, 0, 0));
  double total = 0;
  for (size_t e = 0; e < model.shapes.size(); ++e) total += expression_weights[e];
  for (size_t e = 0; e < model.shapes.size(); ++e) {
    const double w =
        total != 0 ? expression_weights[e] / total : 1.0 / static_cast<double>(model.shapes.size());
    for (int k = 0; k < rig.n_points; ++k) shape[k] += w * model.shapes[e][k];
  }
  std::vector<cv::Point3d> rigid_shape;
  Points rigid_points;
  for (int k : rig.rigid_points) rigid_shape.push_back(shape[k]), rigid_points.push_back(points[k]);
  try {
    out.rotation = FitOrthoCamera(rigid_shape, rigid_points).rotation;
  } catch (const RunError&) {
    return out;  // degenerate points
  }
  out.ok = true;
  out.angles = AnglesFromRotation(out.rotation);
  for (const auto& x : shape) out.depth.push_back((out.rotation * cv::Vec3d(x.x, x.y, x.z))[2]);
  return out;
}

}  // namespace retarget
