// Image files written through OpenCV's codecs, loaded the first time an image is written.
// Linked in, libopencv_imgcodecs brings GDAL and some eighty more libraries into every start
// of the program (most of what a start costs); loaded here, only the commands that write an
// image pay for it. Images are read through FFmpeg
// (media/image_file.h).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace retarget {

// cv::imwrite(path, image): false when the extension names no format OpenCV writes; throws
// cv::Exception where cv::imwrite does.
bool WriteImageFile(const std::string& path, const cv::Mat& image);

// Writes an image through a SafeOutput (temp file, rename): RunError when OpenCV cannot.
void WriteImageSafely(const std::string& path, const cv::Mat& image, bool overwrite);

}  // namespace retarget
