#include <catch2/catch.hpp>

#include <cmath>

#include "app/pose_plot.h"
#include "face/face_results.h"

namespace retarget {

TEST_CASE("The pose plot keeps bounded memory and draws every series", "[plot]") {
  PosePlot plot({"neutral", "smile"});
  StreamInfo stream;
  stream.time_base = {1, 30};
  for (int t = 0; t < 100000; ++t) {  // about an hour at 30 fps
    Frame f;
    f.index = t, f.pts = t;
    f.status = t % 300 < 30 ? FrameStatus::kPassthrough : FrameStatus::kOk;
    FitResult& fit = f.Put(FitResult{});
    fit.ok = true;
    fit.weights = {0.5 + 0.5 * std::sin(t / 50.0), 0.5 - 0.5 * std::sin(t / 50.0)};
    Orientation& orientation = f.Put(Orientation{});
    orientation.ok = true;
    orientation.angles.yaw_deg = 30 * std::sin(t / 90.0);
    plot.Add(f, stream);
  }
  CHECK(plot.samples() < PosePlot::kMaxSamples);
  CHECK(plot.samples() > PosePlot::kMaxSamples / 4);
  const cv::Mat image = plot.Draw();
  CHECK(image.size() == cv::Size(1200, 640));
  CHECK(cv::countNonZero(image.reshape(1) != 255) > 10000);  // lines, text and shading
}

}  // namespace retarget
