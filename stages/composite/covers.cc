#include "stages/composite/covers.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace retarget::composite {

cv::Mat Occlusion(const cv::Mat& lab, const cv::Mat& skin, const SkinColour& colour, double unit) {
  cv::Mat cover = cv::Mat::zeros(lab.size(), CV_32F);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    const uchar* in = skin.ptr<uchar>(y);
    float* c = cover.ptr<float>(y);
    for (int x = 0; x < lab.cols; ++x) {
      if (!in[x]) continue;
      c[x] = static_cast<float>(std::clamp(SkinDistance(p[x], colour) - colour.sigmas, 0.0, 1.0));
    }
  }
  const int grow = std::max(1, int(0.03 * unit));
  cv::dilate(cover, cover,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));
  cv::GaussianBlur(cover, cover, {0, 0}, std::max(0.7, 0.02 * unit));
  return cover;
}

}  // namespace retarget::composite
