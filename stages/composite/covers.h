// What covers the face: where something that is not skin lies over the skin areas, the
// frame stays in front.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

#include "stages/composite/skin_colour.h"

namespace retarget::composite {

// Where something that is not skin covers the skin areas of a face: far from that skin's
// colour (chroma), or far darker. Soft-edged, 0..1, at the working scale.
cv::Mat Occlusion(const cv::Mat& lab, const cv::Mat& skin, const SkinColour& colour, double unit);

}  // namespace retarget::composite
