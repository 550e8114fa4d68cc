// Still images (PNG, JPEG, PPM, BMP, TIFF, WebP, ...) read through FFmpeg's image decoders,
// which the program links anyway for video: reading a rig's photos costs no library loads.
// EXIF orientation is applied as OpenCV's imread applies it, so phone photos come upright.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace retarget {

// The image as 8-bit BGR, upright; empty when the file cannot be read as a still image
// (missing, not an image, a video, over 2^30 pixels: OpenCV's limit).
cv::Mat ReadImageFile(const std::string& path);

}  // namespace retarget
