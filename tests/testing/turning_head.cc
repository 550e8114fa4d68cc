#include "tests/testing/turning_head.h"

#include <fmt/format.h>

#include <cmath>

namespace retarget::testing {

TurningHead::TurningHead(const std::string& spec, int frames, bool second_person,
                         bool starts_turned)
    : frames_(frames), second_person_(second_person), starts_turned_(starts_turned) {
  const size_t eq = spec.find('=');
  pitch_ = spec.substr(0, eq) == "pitch";
  degrees_ = std::stod(spec.substr(eq + 1));
}

cv::Mat TurningHead::Frame(int t, Points* truth) const {
  cv::Mat frame(720, 1280, CV_8UC3);
  cv::RNG rng(static_cast<uint64_t>(t) + 1);
  const double angle = 2 * M_PI * t / frames_;
  const double phase = starts_turned_ ? std::cos(angle) : std::sin(angle);
  const double turn = degrees_ * phase * phase;  // 0 -> degrees -> 0 (or from degrees), twice
  Camera camera;
  camera.scale = 1.7;
  camera.centre = {640 + 60 * std::sin(2 * M_PI * t / (0.7 * frames_)), 360};
  const HeadAngles pose = pitch_ ? HeadAngles{0, turn, 0} : HeadAngles{turn, 0, 0};
  frame.setTo(cv::Scalar(110, 120, 130));
  if (second_person_) {
    Camera beside = camera;
    beside.centre = {1230 - 10 * std::sin(2 * M_PI * t / frames_), 380};
    RenderBystander(frame, beside);
  }
  *truth = generator_.Render(frame, pose, {{"neutral", 1.0}}, camera);
  cv::Mat noise(frame.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  cv::Mat noisy;
  frame.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(frame, CV_8UC3);
  return frame;
}

std::string TurningHead::Name() const {
  return fmt::format("the generated head {} {} {:.0f}{}",
                     starts_turned_ ? "starting turned, from" : "turning to",
                     pitch_ ? "pitch" : "yaw", degrees_,
                     second_person_ ? ", another person at the frame's edge" : "");
}

}  // namespace retarget::testing
