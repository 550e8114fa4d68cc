#include "app/pose_plot.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "face/face_results.h"

namespace retarget {
namespace {}  // namespace

void PosePlot::Add(const Frame& frame, const StreamInfo& stream) {
  Sample s;
  s.time_s = double(frame.pts) * stream.time_base.value();
  const FitResult* fit = frame.Find<FitResult>();
  const Orientation* orientation = frame.Find<Orientation>();
  const bool face =
      fit && fit->ok && orientation && orientation->ok && frame.status != FrameStatus::kPassthrough;
  s.face = face ? 1 : 0;
  if (face) {
    s.yaw = orientation->angles.yaw_deg, s.pitch = orientation->angles.pitch_deg,
    s.roll = orientation->angles.roll_deg;
    s.weights = fit->weights;
  }
  s.weights.resize(expressions_.size(), 0.0);
  // Average `stride_` frames into one sample.
  if (pending_ == 0) {
    accumulating_ = s;
  } else {
    Sample& a = accumulating_;
    a.yaw += s.yaw, a.pitch += s.pitch, a.roll += s.roll, a.face += s.face;
    for (size_t e = 0; e < s.weights.size(); ++e) a.weights[e] += s.weights[e];
  }
  if (++pending_ < stride_) return;
  Sample a = accumulating_;
  const double n = pending_;
  const double with_face = std::max(1.0, a.face);
  a.yaw /= with_face, a.pitch /= with_face, a.roll /= with_face;
  for (auto& w : a.weights) w /= with_face;
  a.face /= n;
  a.merged = pending_;
  pending_ = 0;
  samples_.push_back(a);
  if (samples_.size() >= kMaxSamples) {  // halve: merge neighbours
    std::vector<Sample> halved;
    for (size_t i = 0; i + 1 < samples_.size(); i += 2) {
      Sample m = samples_[i];
      const Sample& b = samples_[i + 1];
      const double fa = m.face * m.merged, fb = b.face * b.merged, f = std::max(1e-9, fa + fb);
      m.yaw = (m.yaw * fa + b.yaw * fb) / f, m.pitch = (m.pitch * fa + b.pitch * fb) / f;
      m.roll = (m.roll * fa + b.roll * fb) / f;
      for (size_t e = 0; e < m.weights.size(); ++e)
        m.weights[e] = (m.weights[e] * fa + b.weights[e] * fb) / f;
      m.face = (fa + fb) / (m.merged + b.merged);
      m.merged += b.merged;
      halved.push_back(m);
    }
    samples_ = std::move(halved);
    stride_ *= 2;
  }
}

cv::Mat PosePlot::Draw(cv::Size size) const {
  cv::Mat image(size, CV_8UC3, cv::Scalar::all(255));
  if (samples_.empty()) return image;
  const int left = 70, right = size.width - 20, gap = 40;
  const int top1 = 30, bottom1 = size.height / 2 - gap / 2, top2 = size.height / 2 + gap / 2,
            bottom2 = size.height - 40;
  const double t0 = samples_.front().time_s, t1 = std::max(t0 + 1e-6, samples_.back().time_s);
  auto x_of = [&](double t) { return left + (right - left) * (t - t0) / (t1 - t0); };
  double span = 10;
  for (const auto& s : samples_)
    if (s.face > 0) span = std::max({span, std::abs(s.yaw), std::abs(s.pitch), std::abs(s.roll)});
  span = std::ceil(span / 10) * 10;
  auto y1 = [&](double deg) { return bottom1 - (bottom1 - top1) * (deg + span) / (2 * span); };
  auto y2 = [&](double w) {
    return bottom2 - (bottom2 - top2) * std::clamp((w + 0.2) / 1.4, 0.0, 1.0);
  };
  // Frames without a face, shaded.
  for (size_t i = 0; i < samples_.size(); ++i)
    if (samples_[i].face < 0.5) {
      const double xa = x_of(samples_[i].time_s),
                   xb = i + 1 < samples_.size() ? x_of(samples_[i + 1].time_s) : right;
      cv::rectangle(image, cv::Point(int(xa), top1), cv::Point(int(std::ceil(xb)), bottom2),
                    cv::Scalar(228, 228, 228), -1);
    }
  const cv::Scalar axis(120, 120, 120), grid(215, 215, 215);
  for (double d = -span; d <= span + 1e-9; d += span / 2) {
    cv::line(image, {left, int(y1(d))}, {right, int(y1(d))}, d == 0 ? axis : grid, 1);
    cv::putText(image, fmt::format("{:+.0f}", d), {8, int(y1(d)) + 5}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, axis, 1, cv::LINE_AA);
  }
  for (double w : {0.0, 0.5, 1.0}) {
    cv::line(image, {left, int(y2(w))}, {right, int(y2(w))}, w == 0 ? axis : grid, 1);
    cv::putText(image, fmt::format("{:.1f}", w), {20, int(y2(w)) + 5}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, axis, 1, cv::LINE_AA);
  }
  const double tick = std::max(1.0, std::pow(10.0, std::floor(std::log10(t1 - t0))) / 2);
  for (double t = std::ceil(t0 / tick) * tick; t <= t1; t += tick) {
    cv::line(image, {int(x_of(t)), bottom2}, {int(x_of(t)), bottom2 + 5}, axis, 1);
    cv::putText(image, fmt::format("{:g} s", t), {int(x_of(t)) - 12, bottom2 + 22},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  auto series = [&](auto value, auto y, cv::Scalar colour) {
    for (size_t i = 1; i < samples_.size(); ++i) {
      if (samples_[i - 1].face < 0.5 || samples_[i].face < 0.5) continue;
      cv::line(image, {int(x_of(samples_[i - 1].time_s)), int(y(value(samples_[i - 1])))},
               {int(x_of(samples_[i].time_s)), int(y(value(samples_[i])))}, colour, 2, cv::LINE_AA);
    }
  };
  const cv::Scalar colours[] = {{200, 80, 40},  {40, 160, 40},  {40, 40, 200},
                                {160, 40, 160}, {40, 160, 200}, {120, 120, 0}};
  series([](const Sample& s) { return s.yaw; }, y1, colours[0]);
  series([](const Sample& s) { return s.pitch; }, y1, colours[1]);
  series([](const Sample& s) { return s.roll; }, y1, colours[2]);
  int lx = left + 10;
  for (const auto& [name, c] : {std::pair<const char*, cv::Scalar>{"yaw", colours[0]},
                                {"pitch", colours[1]},
                                {"roll", colours[2]}}) {
    cv::putText(image, name, {lx, top1 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 2, cv::LINE_AA);
    lx += 80;
  }
  cv::putText(image, "degrees", {right - 80, top1 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, axis, 1,
              cv::LINE_AA);
  lx = left + 10;
  for (size_t e = 0; e < expressions_.size(); ++e) {
    const cv::Scalar c = colours[(e + 3) % 6];
    series([e](const Sample& s) { return s.weights[e]; }, y2, c);
    cv::putText(image, expressions_[e], {lx, top2 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 2,
                cv::LINE_AA);
    lx += 20 + 12 * int(expressions_[e].size());
  }
  cv::putText(image, "expression weight", {right - 160, top2 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              axis, 1, cv::LINE_AA);
  return image;
}

}  // namespace retarget
