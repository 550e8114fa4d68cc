// Image files through OpenCV's codecs, loaded the first time an image is read or written.
// Linked in, libopencv_imgcodecs brings GDAL and some eighty more libraries into every start
// of the program (0.13-0.25 s before main() on our machines, most of what a start costs);
// loaded here, that happens on the thread that reads the rig, beside the landmark model's
// loading, and never for commands that read no image.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace retarget {

// cv::imread(path, flags): empty when the file cannot be read as an image.
cv::Mat ReadImageFile(const std::string& path, int flags = 1 /* cv::IMREAD_COLOR */);

// cv::imwrite(path, image): false when the extension names no format OpenCV writes; throws
// cv::Exception where cv::imwrite does.
bool WriteImageFile(const std::string& path, const cv::Mat& image);

}  // namespace retarget
