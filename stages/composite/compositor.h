// The synthesized inner face laid over a reference image (paper Fig. 5 and 7): hair, face
// outline and background stay the reference's.
//
// The mask is the face outline polygon of the synthesized points (ibug68: jaw and brows),
// intersected with what was textured; alpha rises smoothly with the distance inside its edge
// over feather_px, so it is zero at the edge and every pixel outside the mask is left exactly
// as it was. Colour correction matches the synthesized face's low-frequency colour to the
// reference face under it, in YCbCr terms: luma locally (the ratio of Gaussian means of
// sigma a share of the face size, bounded), so the reference's lighting falls on the face;
// chroma by one shift of the mean, so the skin tone agrees without blotches. Poisson blending
// (cv::seamlessClone) is the alternative.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "pipeline/options.h"
#include "stages/rig/pts_io.h"
#include "stages/synthesize/texture_mapper.h"

namespace retarget {

enum class BlendMode { kFeather, kPoisson };

struct CompositeOptions {
  BlendMode mode = BlendMode::kFeather;
  int feather_px = 12;            // width of the soft edge, inside the mask
  bool color_correct = true;      // match the reference's low-frequency colour
  double color_sigma_frac = 0.2;  // lighting-matching blur, as a share of the face size
  int fade_frames = 6;            // video: frames over which a face fades back in after a loss

  static const OptionTable<CompositeOptions>& Table();
};

struct CompositeResult {
  static constexpr const char* kSlot = "composite";
  cv::Rect roi;   // the region that may have changed
  cv::Mat alpha;  // roi-sized, float 0..1 (after `opacity`)
};

// Composites `face` into `image` (8-bit BGR, modified in place). `outline` lists the point
// indices of the face outline polygon (empty: the convex hull of all points). `opacity`
// scales alpha (fades in and out of lost stretches).
CompositeResult CompositeFace(cv::Mat& image, const SynthesizedFace& face, const Points& points,
                              const std::vector<int>& outline, const CompositeOptions& options,
                              double opacity = 1.0);

}  // namespace retarget
