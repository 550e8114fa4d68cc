#include "tests/testing/moving_face.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>

#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {

MovingFaceOptions SmallFaceClip(cv::Size size, double face_px) {
  MovingFaceOptions o;
  o.photo = kShippedPhoto;
  o.size = size;
  o.face_px = face_px;
  return o;
}

MovingFace::MovingFace(MovingFaceOptions options) : options_(options) {
  const TestPhoto photo = LoadTestPhoto(options.photo);
  photo_ = photo.image;
  points_ = photo.points;
  std::vector<cv::Point2f> f(points_.begin(), points_.end());
  const cv::Rect2f box = cv::boundingRect(f);
  centre_ = {box.x + box.width / 2.0, box.y + box.height / 2.0};
  scale_ = options.face_px / box.width;
}

cv::Mat MovingFace::Frame(int t, Points* truth) const {
  const double s = t / options_.fps;
  // A smooth path: drift across, bob, a slow in-plane turn and a zoom.
  const cv::Point2d at(options_.size.width * (options_.centre.x + 0.18 * std::sin(0.6 * s)),
                       options_.size.height * (options_.centre.y + 0.08 * std::sin(1.1 * s + 0.5)));
  const double angle = 8.0 * std::sin(0.45 * s);
  const double zoom = scale_ * (1.0 + 0.12 * std::sin(0.35 * s));
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(centre_), angle, zoom);
  m.at<double>(0, 2) += at.x - centre_.x;
  m.at<double>(1, 2) += at.y - centre_.y;
  cv::Mat frame;
  cv::warpAffine(photo_, frame, m, options_.size, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::Mat noise(frame.size(), CV_16SC3);
  cv::RNG rng(options_.seed * 7919u + static_cast<unsigned>(t));
  rng.fill(noise, cv::RNG::NORMAL, 0, options_.noise_sigma);
  cv::Mat noisy;
  frame.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(frame, CV_8UC3);
  if (truth) {
    truth->clear();
    for (const auto& p : points_)
      truth->emplace_back(m.at<double>(0, 0) * p.x + m.at<double>(0, 1) * p.y + m.at<double>(0, 2),
                          m.at<double>(1, 0) * p.x + m.at<double>(1, 1) * p.y + m.at<double>(1, 2));
  }
  return frame;
}

}  // namespace retarget::testing
