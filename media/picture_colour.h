// A decoded picture's colours in 8-bit BGR, by the picture's own colour matrix and range:
// the whole of it, or only a part (the stages that look at pixels look at the face), so that
// a frame's other pixels go to the encoder as decoded without a conversion ffmpeg would not
// make.
#pragma once

#include <opencv2/core.hpp>

#include "media/av_util.h"

struct AVFrame;  // libav's

namespace retarget {

class PictureColour {
 public:
  // An 8-bit BGR image of the picture's size, not filled, with a spare row below (swscale's
  // SIMD may write past a row's end).
  static cv::Mat Image(const AVFrame& picture);
  // The whole picture in 8-bit BGR (in an Image).
  cv::Mat Whole(const AVFrame& picture);
  // `rect` of the picture converted into the same place of `bgr` (8-bit BGR, the picture's
  // size), and nothing else of it: converted from corners on the chroma grid over a size
  // rounded up to 16 px (so that the converter is seldom made anew, and its columns take the
  // whole picture's code path); a format without planes to start inside, from the whole
  // picture. Returns `rect` within the picture.
  cv::Rect Part(const AVFrame& picture, cv::Rect rect, cv::Mat& bgr);

 private:
  SwsContext* Converter(const AVFrame& picture, int width, int height);
  av::SwsPtr sws_;
  int width_ = 0, height_ = 0, format_ = -1, matrix_ = -1, range_ = -1;
};

}  // namespace retarget
