// Laying the face over the frame: its feathered alpha, the blend itself (16 pixels at a
// time) and Poisson cloning.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>

namespace retarget::composite {

// Alpha rising smoothly (smoothstep) with the distance inside the mask's edge, where the
// ROI's edge counts as an edge: 0 on and outside it, 1 from r px in; every pixel outside
// the mask keeps exactly 0. The distance is smooth, so it is computed on the mask scaled
// down as far as the ramp keeps about 6 px (shrunk to where the mask is whole, so it
// stays inside), and scaled back up. `peak` is the largest alpha.
cv::Mat FeatherAlpha(const cv::Mat& mask, int r, float* peak);

// 16 bytes as four vectors of floats, and back: rounded as cv::saturate_cast rounds (to
// nearest, ties to even) and saturated.
void ToFloats(const cv::v_uint8x16& v, cv::v_float32x4 (&f)[4]);

cv::v_uint8x16 FromFloats(const cv::v_float32x4 (&f)[4]);

// seamlessClone of the face into the image over the alpha's support; false when empty.
bool PoissonClone(const cv::Mat& image, const cv::Mat& alpha, const cv::Rect& roi,
                  cv::Mat* synthesized);

// One channel of 16 pixels blended: a * s + (1 - a) * d.
cv::v_uint8x16 Blend16(const cv::v_float32x4 (&a)[4], const cv::v_uint8x16& s,
                       const cv::v_uint8x16& d);

// target = alpha * face + (1 - alpha) * target (alpha is 0 outside the mask, where this
// leaves the target as it is), 16 pixels at a time.
void BlendInto(cv::Mat& target, const cv::Mat& synthesized, const cv::Mat& alpha);

// `mask` (8-bit) with every hole inside it filled: what its outer edges enclose.
cv::Mat WithHolesFilled(const cv::Mat& mask);
// A copy of `bgr` with the pixels of `holes` painted from around them (inpainting).
cv::Mat WithHolesPainted(const cv::Mat& bgr, const cv::Mat& holes);

}  // namespace retarget::composite
