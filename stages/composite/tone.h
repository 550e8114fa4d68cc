// The tone: the subject's face in the performer's skin tone and shading (CIELAB, on skin).
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

#include "stages/composite/compositor.h"
#include "stages/composite/work_scale.h"

namespace retarget::composite {

// A one-channel image as `channels` equal channels.
cv::Mat Replicated(const cv::Mat& one, int channels);

// The low-pass of every channel of `image` over `mask` (a normalised convolution: what is
// outside the mask is filled from the skin around it). Low-frequency, so computed on a copy
// scaled down until sigma is about 3 px. `support`: the share of the mask around each pixel.
cv::Mat MaskedLowPass(const cv::Mat& image, const cv::Mat& mask, double sigma,
                      cv::Mat* support = nullptr);

// The tone as a correction of the subject's face at the working scale, in BGR (what the face
// is to become, computed in Lab, less what it is): a smooth map, added at full size where a
// pixel costs an addition.
struct ToneMap {
  cv::Mat bgr;  // float, 3 channels, working scale
};

// The subject's face in the performer's tone and light, in Lab: lightness by the performer's
// shading (the two skins' low-passes exchanged, the subject's detail kept); chroma by the
// performer's skin tone where it lies (their low-pass of the skin's chroma for the
// subject's: a flush on the cheeks, a paler forehead), the subject's chroma detail scaled by
// the spreads' ratio, bounded (more would saturate lips and eyes). Dark pixels (the mouth's
// inside, pupils, lashes) keep their chroma: a skin's would tint them.
ToneMap Tone(const WorkScale& w, double unit, const CompositeOptions& options,
             CompositeState* state, bool primed);

// The tone applied at full size, 16 values at a time.
cv::Mat ApplyTone(const cv::Mat& face_bgr, const ToneMap& t, int factor);

}  // namespace retarget::composite
