// Synthetic ground truth: a textured 3-D head rendered at known poses and
// expressions, with its 68 iBUG landmarks projected exactly.
//
// The head is a dense surface (a grid of thousands of vertices) shaped by a thin-plate
// spline through the landmarks' 3-D positions on an ellipsoid, so the 68-point mesh is an
// approximation of it, as for a real face. Expressions move the landmarks and deform the
// surface with them, and change the texture where a real face would (smile creases, a dark
// open mouth). The texture is painted: skin with noise, eyes with iris and pupil, lids,
// brows, lips, nostrils, hair and ears. A seed varies shape, skin tone and texture, so a
// performer can differ from the subject. Rendering: Lambert shading, z-buffer, orthographic
// or perspective camera.
#pragma once

#include <opencv2/core.hpp>

#include <map>
#include <string>
#include <vector>

#include "face/head_pose.h"
#include "stages/rig/pts_io.h"

namespace retarget::testing {

struct Camera {
  double scale = 2.0;            // px per mm at the head centre
  cv::Point2d centre{320, 240};  // image position of the head centre
  double focal_mm = 0;           // 0: orthographic; else perspective, camera this far away
};

class FaceGenerator {
 public:
  explicit FaceGenerator(unsigned seed = 1);

  // Expression weights by name: neutral, smile, open, brows, knit, blink (missing ones 0, neutral
  // takes the rest); and the gaze, "gaze_x" and "gaze_y": the irises moved this many mm from
  // looking ahead (x toward the image's right for a frontal head, y down).
  using Weights = std::map<std::string, double>;

  // Renders over `background` (its size is the frame's) and returns the 68 true points.
  // Drawn at twice the size and averaged down: smooth silhouettes and hair edges.
  Points Render(cv::Mat& background, const HeadAngles& pose, const Weights& expression,
                const Camera& camera) const;
  // The 68 landmarks in 3-D (head frame, mm) at this expression.
  std::vector<cv::Point3d> Landmarks(const Weights& expression) const;

 private:
  // Render at the camera's own size: aliased edges.
  Points RenderAt(cv::Mat& background, const HeadAngles& pose, const Weights& expression,
                  const Camera& camera) const;

  cv::Vec3b Texel(double u, double v, const Weights& expression) const;

  unsigned seed_;
  std::vector<cv::Point3d> identity_;  // neutral landmarks of this identity
  cv::Vec3d skin_;
  cv::Mat noise_;  // texture noise, 256x256
  double iris_hue_ = 0;
};

// Another person drawn into `frame` at `camera` (identity seed 3, neutral, turned 10 degrees):
// the bystander at a frame's edge that a track must never slide onto.
void RenderBystander(cv::Mat& frame, const Camera& camera);

}  // namespace retarget::testing
