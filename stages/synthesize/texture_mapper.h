// Triangle-wise affine texture mapping blended from several photos (paper section 4.2).
//
// The target mesh is rasterized once per frame into a triangle index map (front-facing
// triangles only; where front-facing triangles overlap, as the nose over the far cheek at
// large yaw, the nearer one wins by depth order from the 3-D shape). Each source photo is
// then sampled with one cv::remap through per-triangle affine maps, and the samples are
// summed with the blending weights. A triangle that is reverse in a source photo (turned
// away there) takes no texture from it; the other sources' weights are renormalised.
//
// Weights may differ per point (a smiling mouth under neutral brows): each pixel takes its
// triangle's corner weights interpolated, so texture changes smoothly across the mesh.
// Triangles of layer 0 (the inside of the mouth and eyes) are drawn first, behind the
// others, and may have points of their own (an eye at its open shape, covered by a lowered
// lid).
#pragma once

#include <opencv2/core.hpp>

#include <utility>
#include <vector>

#include "face/face_results.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/blend_weights.h"

namespace retarget {

struct TexturePhoto {
  cv::Mat image;  // 8-bit BGR
  Points points;  // its N points
};

struct FaceRequest {
  FaceRequest() = default;
  // What every request names; the rest as below unless set.
  FaceRequest(Points target, std::vector<double> target_depth, std::vector<BlendSource> blend,
              cv::Size size, bool cull_reverse = true)
      : points(std::move(target)),
        depth(std::move(target_depth)),
        sources(std::move(blend)),
        canvas(size),
        cull(cull_reverse) {}

  Points points;                     // the target's N points, canvas pixels
  std::vector<double> depth;         // per point, camera-space z (larger = farther)
  std::vector<BlendSource> sources;  // photos and weights (sum 1)
  cv::Size canvas;                   // the target image size
  bool cull = true;                  // false: draw reverse triangles and use every source
  // Per source and point, the weight there; empty: each source's weight everywhere.
  std::vector<std::vector<float>> point_weights;
  Points interior_points;  // where layer-0 triangles are drawn; empty: `points`
  // Per source and triangle: the share of its weight it gives there (0..1, 0: no texture);
  // empty: all of it. A share eased to 0 lets a source leave a triangle without a switch.
  std::vector<std::vector<float>> shares;
  // Per point, how opaque the face is there (0..1), interpolated into the mask; empty: 1.
  std::vector<float> point_alpha;
};

class TextureMapper {
 public:
  // `layers`: per triangle, 0 for the mouth's and eyes' inside (drawn first), 1 for the rest;
  // empty: all 1.
  TextureMapper(std::vector<TexturePhoto> photos, std::vector<Triangle> triangles,
                std::vector<int> layers = {});
  SynthesizedFace Synthesize(const FaceRequest& request) const;
  const std::vector<Triangle>& triangles() const { return triangles_; }

 private:
  std::vector<TexturePhoto> photos_;
  std::vector<Triangle> triangles_;
  std::vector<int> layers_;
  std::vector<std::vector<bool>> front_;  // [photo][triangle]: faces the camera there
};

}  // namespace retarget
