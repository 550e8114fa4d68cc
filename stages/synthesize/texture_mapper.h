// Triangle-wise affine texture mapping blended from several photos (paper section 4.2).
//
// The target mesh is rasterized once per frame into a triangle index map (front-facing
// triangles only; where front-facing triangles overlap, as the nose over the far cheek at
// large yaw, the nearer one wins by depth order from the 3-D shape). Each source photo is
// then sampled with one cv::remap through per-triangle affine maps, and the samples are
// summed with the blending weights. A triangle that is reverse in a source photo (turned
// away there) takes no texture from it; the other sources' weights are renormalised.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "stages/face/face_results.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/blend_weights.h"

namespace retarget {

struct TexturePhoto {
  cv::Mat image;  // 8-bit BGR
  Points points;  // its N points
};

struct FaceRequest {
  Points points;                     // the target's N points, canvas pixels
  std::vector<double> depth;         // per point, camera-space z (larger = farther)
  std::vector<BlendSource> sources;  // photos and weights (sum 1)
  cv::Size canvas;                   // the target image size
  bool cull = true;                  // false: draw reverse triangles and use every source
};

class TextureMapper {
 public:
  TextureMapper(std::vector<TexturePhoto> photos, std::vector<Triangle> triangles);
  SynthesizedFace Synthesize(const FaceRequest& request) const;
  const std::vector<Triangle>& triangles() const { return triangles_; }

 private:
  std::vector<TexturePhoto> photos_;
  std::vector<Triangle> triangles_;
  std::vector<std::vector<bool>> front_;  // [photo][triangle]: faces the camera there
};

}  // namespace retarget
