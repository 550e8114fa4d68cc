#include <catch2/catch.hpp>

#include <cmath>

#include "pipeline/app/pose_plot.h"

namespace retarget {

TEST_CASE("The pose plot keeps bounded memory and draws every series", "[plot]") {
  PosePlot plot({"neutral", "smile"});
  StreamInfo stream;
  stream.time_base = {1, 30};
  for (int t = 0; t < 100000; ++t) {  // about an hour at 30 fps
    Frame f;
    f.index = t, f.pts = t;
    f.status = t % 300 < 30 ? FrameStatus::kPassthrough : FrameStatus::kOk;
    f.fit.ok = true;
    f.fit.weights = {0.5 + 0.5 * std::sin(t / 50.0), 0.5 - 0.5 * std::sin(t / 50.0)};
    f.orientation.ok = true;
    f.orientation.yaw_deg = 30 * std::sin(t / 90.0);
    plot.Add(f, stream);
  }
  CHECK(plot.samples() < PosePlot::kMaxSamples);
  CHECK(plot.samples() > PosePlot::kMaxSamples / 4);
  const cv::Mat image = plot.Draw();
  CHECK(image.size() == cv::Size(1200, 640));
  CHECK(cv::countNonZero(image.reshape(1) != 255) > 10000);  // lines, text and shading
}

}  // namespace retarget
