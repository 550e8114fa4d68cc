// The face and the frame under it at a working scale (the eyes about 32 px apart):
// everything low-frequency (statistics, shading, tone, occlusion) is the same there and
// costs a fraction.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

#include "stages/composite/skin_colour.h"

namespace retarget::composite {

constexpr double kWorkEyes = 32;  // the eyes' distance at the working scale
struct WorkScale {
  double scale = 1;               // working pixels per frame pixel
  cv::Mat face, frame;            // Lab, float (8-bit Lab units: L 0..255, a and b around 128)
  cv::Mat face_skin, frame_skin;  // the skin areas (with the forehead band): the shading
  cv::Mat face_sure, frame_sure;  // sure skin, below the brows: the statistics
  cv::Mat frame_cover;            // where the performer's cover is looked for
  cv::Mat face_band;              // the subject's forehead band: where its photo's cover is
  SkinColour face_colour, frame_colour;  // of the skins, robust
};

// 8-bit BGR scaled down to `size` (area averaging), in Lab.
cv::Mat SmallLab(const cv::Mat& bgr, cv::Size size);
// A mask scaled down to `size`: set where it covers most of a working pixel.
cv::Mat SmallMask(const cv::Mat& mask, cv::Size size);

// A map of working scale `factor` up to `size` (the last partial block as the last pixel):
// one replicated pixel past the map's edge, so the full-size result is a view, not a copy.
cv::Mat Upscaled(const cv::Mat& map, int factor, cv::Size size);

}  // namespace retarget::composite
