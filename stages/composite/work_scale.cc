#include "stages/composite/work_scale.h"

#include <opencv2/imgproc.hpp>

namespace retarget::composite {

cv::Mat SmallLab(const cv::Mat& bgr, cv::Size size) {
  cv::Mat small;
  cv::resize(bgr, small, size, 0, 0, cv::INTER_AREA);
  return BgrToLab(small);
}

cv::Mat SmallMask(const cv::Mat& mask, cv::Size size) {
  cv::Mat small;
  cv::resize(mask, small, size, 0, 0, cv::INTER_AREA);
  cv::threshold(small, small, 200, 255, cv::THRESH_BINARY);
  return small;
}

cv::Mat Upscaled(const cv::Mat& map, int factor, cv::Size size) {
  cv::Mat padded = map, up;
  const int right = size.width > map.cols * factor, bottom = size.height > map.rows * factor;
  if (right || bottom) cv::copyMakeBorder(map, padded, 0, bottom, 0, right, cv::BORDER_REPLICATE);
  cv::resize(padded, up, {padded.cols * factor, padded.rows * factor}, 0, 0, cv::INTER_LINEAR);
  return up(cv::Rect(0, 0, size.width, size.height));
}

}  // namespace retarget::composite
