// The look: the face's sharpness and grain matched to the performer's skin.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "stages/composite/compositor.h"

namespace retarget::composite {

// The high-frequency energy of grey `image` over `mask`: the spread of what a small blur
// takes, computed over the mask's box only.
double HighFrequency(const cv::Mat& image, const cv::Mat& mask);

// The face's sharpness and grain matched to the performer's skin, on lightness as a viewer
// sees it: a photo sharper than the video is blurred, a softer one sharpened, and grain where
// detail alone falls short. Judged on the cheeks.
void MatchGrain(cv::Mat& face_bgr, const cv::Mat& frame_bgr, const cv::Mat& face_cheeks,
                const cv::Mat& frame_cheeks, const CompositeOptions& options, CompositeState* state,
                bool primed, uint64_t seed);

}  // namespace retarget::composite
