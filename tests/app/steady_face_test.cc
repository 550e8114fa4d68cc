// A still performer gives a still face (issue 37, "no popping"): every per-frame decision
// that changes how the drawn face looks (the look match's blur, sharpening and grain, the
// tone, the blend of photos) must glide, so where the performer does not move the output's
// face changes from frame to frame about as little as the input's does, and never jumps.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

namespace {

// The output's face may change this much more than the input's (its grain is fresh noise
// every frame, as the video's own is); no frame more than kMostOverMedian times the input's
// median change.
constexpr double kMostOverInput = 1.5, kMostOverMedian = 3.0;
constexpr int kFrames = 60;
constexpr double kSensorNoise = 3.0;  // the camera's noise, grey levels

double MedianOf(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Each frame's mean |change| from the frame before inside `face`.
std::vector<double> Changes(const std::vector<cv::Mat>& video, const cv::Mat& face) {
  std::vector<double> out;
  for (size_t f = 1; f < video.size(); ++f) {
    cv::Mat diff;
    cv::absdiff(video[f], video[f - 1], diff);
    out.push_back(cv::mean(diff, face)[0]);
  }
  return out;
}

}  // namespace

TEST_CASE("A still performer's face stays still: no frame's look jumps", "[cli][steady]") {
  TempDir dir;
  const FaceGenerator performer(5);
  cv::Mat still(360, 480, CV_8UC3, cv::Scalar(110, 120, 115));
  Camera camera;
  camera.scale = 1.6, camera.centre = {240, 180};
  const Points points = performer.Render(still, {6, -3, 0}, {{"neutral", 1.0}}, camera);
  // The same face every frame, under a camera's fresh noise, kept losslessly (x264 would
  // smooth the noise away and leave a clip stiller than any camera's).
  for (int t = 0; t < kFrames; ++t) {
    cv::Mat frame = still.clone(), noise(still.size(), CV_16SC3), wide;
    cv::RNG rng(static_cast<uint64_t>(t) + 1);
    rng.fill(noise, cv::RNG::NORMAL, 0, kSensorNoise);
    frame.convertTo(wide, CV_16SC3);
    wide += noise;
    wide.convertTo(frame, CV_8UC3);
    char name[32];
    std::snprintf(name, sizeof name, "f%03d.png", t);
    REQUIRE(cv::imwrite(dir / name, frame));
  }
  Ffmpeg({"-framerate", "30", "-i", dir / "f%03d.png", "-c:v", "ffv1", dir / "still.mkv"});
  const std::string out = dir / "out.mkv";
  const CommandResult r =
      RunRetarget({"-q", "--input", dir / "still.mkv", "--rig", SourceDir() + "/examples/subject",
                   "--set", "encode.codec=ffv1", "--report", dir / "report.jsonl", "-o", out});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto input = DecodeWithFfmpeg(dir / "still.mkv"), output = DecodeWithFfmpeg(out);
  REQUIRE(output.size() == input.size());
  std::vector<cv::Point2f> all(points.begin(), points.end()), hull;
  cv::convexHull(all, hull);
  std::vector<cv::Point> polygon(hull.begin(), hull.end());
  cv::Mat face = cv::Mat::zeros(still.size(), CV_8U);
  cv::fillPoly(face, std::vector<std::vector<cv::Point>>{polygon}, 255);
  // Every frame drawn (a frame shown unchanged would be as still as the input).
  for (const std::string& line : ReadLines(dir / "report.jsonl")) {
    INFO(line.substr(0, 60));
    REQUIRE(line.find("\"status\": \"ok\"") != std::string::npos);
  }
  // After the first second (the rest and the look settle).
  std::vector<double> in = Changes(input, face), got = Changes(output, face);
  in.erase(in.begin(), in.begin() + 30), got.erase(got.begin(), got.begin() + 30);
  const double in_median = MedianOf(in), got_median = MedianOf(got);
  const double got_most = *std::max_element(got.begin(), got.end());
  INFO("input median change " << in_median << ", output median " << got_median << ", most "
                              << got_most);
  CHECK(got_median <= kMostOverInput * in_median);
  CHECK(got_most <= kMostOverMedian * in_median);
}

}  // namespace retarget
