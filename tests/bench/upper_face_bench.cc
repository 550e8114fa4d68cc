// The upper face's first link: how the tracker reads lids, brows and gaze against the truth,
// on the generated performer that blinks, raises its brows and looks about
// (ExpressionPath::kBlinking, 480x360, face ~150 px wide, turning +-15 degrees).
// Per feature: the tracked amplitude over the true one (standard deviations over the clip)
// and their correlation: eye opening (the lids' distance), brow height (over the eyes), each
// over the eyes' distance; gaze, the iris along each eye (corner to corner) against the true
// gaze; and the jitter of the eye opening while the eyes are still (RMS frame-to-frame change
// where the truth changes by less than a tenth of its own spread), over the eyes' distance.
// The later links (the fit, the output) are expression_bench's. Also what locating the
// irises costs a frame.
//   upper_face_bench [FRAMES=150] [KEY=VALUE of the track section...]
//   RETARGET_BENCH_PICTURES=DIR: each frame's eyes, enlarged, with the true points (green),
//   the tracked ones (red) and the irises found (blue), as DIR/eyes_NNN.png.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "face/face_layout.h"
#include "face/iris.h"
#include "pipeline/config_loader.h"
#include "stages/track/face_tracker.h"
#include "stages/track/landmark_detector.h"
#include "stages/track/track_stage.h"
#include "tests/testing/bench_cases.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/ground_truth.h"

using namespace retarget;

namespace {

std::vector<std::string> g_args;

double EyeOpening(const Points& p) {
  return (p[41].y - p[37].y + p[40].y - p[38].y + p[47].y - p[43].y + p[46].y - p[44].y) / 4;
}
double BrowHeight(const Points& p) {
  double eyes = 0, brows = 0;
  for (int k = 36; k < 48; ++k) eyes += p[k].y / 12;
  for (int k = 17; k < 27; ++k) brows += p[k].y / 10;
  return eyes - brows;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = testing::Mean(a), mb = testing::Mean(b);
  double s = 0, sa = 0, sb = 0;
  for (size_t i = 0; i < a.size(); ++i)
    s += (a[i] - ma) * (b[i] - mb), sa += (a[i] - ma) * (a[i] - ma),
        sb += (b[i] - mb) * (b[i] - mb);
  return sa > 0 && sb > 0 ? s / std::sqrt(sa * sb) : 0;
}

struct Series {
  std::vector<double> got, truth;
  void Add(double g, double t) { got.push_back(g), truth.push_back(t); }
  std::string Row() const {
    if (got.size() < 10) return "   -  /  -  ";
    return fmt::format("{:5.2f} / {:5.2f}", testing::Std(got) / testing::Std(truth),
                       Correlation(got, truth));
  }
  // Frame-to-frame change of `got` where the truth barely moves.
  double StillJitter() const {
    const double still = 0.1 * testing::Std(truth);
    double sum = 0;
    int n = 0;
    for (size_t i = 1; i < got.size(); ++i)
      if (std::abs(truth[i] - truth[i - 1]) < still)
        sum += (got[i] - got[i - 1]) * (got[i] - got[i - 1]), ++n;
    return n ? std::sqrt(sum / n) : NAN;
  }
};

// The eyes' strip of `frame`, four times as large, with the points and irises drawn.
void WriteEyes(const std::string& path, const cv::Mat& frame, const Points& truth,
               const TrackResult& r) {
  constexpr int kZoom = 4;
  cv::Rect2d box = KnownBounds(PickPoints(truth, {17, 26, 36, 39, 42, 45, 41, 47}));
  box.x -= 10, box.y -= 10, box.width += 20, box.height += 20;
  const cv::Rect roi = cv::Rect(box) & cv::Rect(0, 0, frame.cols, frame.rows);
  cv::Mat big;
  cv::resize(frame(roi), big, {}, kZoom, kZoom, cv::INTER_CUBIC);
  auto at = [&](cv::Point2d p) { return cv::Point((p - cv::Point2d(roi.tl())) * kZoom); };
  for (int k = 17; k < 48; ++k) {
    cv::circle(big, at(truth[k]), 3, {0, 255, 0}, -1);
    if (r.found) cv::circle(big, at(r.points[k]), 3, {0, 0, 255}, -1);
  }
  for (const Iris& iris : r.irises)
    if (iris.found()) cv::circle(big, at(iris.centre), int(iris.radius * kZoom), {255, 0, 0}, 1);
  cv::imwrite(path, big);
}

}  // namespace

TEST_CASE("upper face bench") {
  testing::ClipSpec spec;
  spec.path_kind = testing::ExpressionPath::kBlinking;
  spec.size = {480, 360};
  spec.scale = 1.5;
  spec.frames = g_args.empty() ? 150 : std::atoi(g_args[0].c_str());
  spec.yaw_amplitude = 15;
  TrackerOptions options;
  ConfigLoader config({BindSection(options)});
  for (size_t i = 1; i < g_args.size(); ++i) config.ApplySet("track." + g_args[i]);
  config.Check();
  const LandmarkDetector68 detector;
  FaceTracker tracker(detector, options);
  const testing::FaceGenerator performer(spec.performer_seed);
  const FaceLayout layout = Ibug68Layout();
  // The true gaze over the eye's width: the generator's irises move in mm.
  const auto neutral = performer.Landmarks({});
  const double eye_mm =
      0.5 * (cv::norm(neutral[39] - neutral[36]) + cv::norm(neutral[45] - neutral[42]));
  Series eye, brow, gaze_x, gaze_y;
  int lost = 0, no_iris = 0, open_frames = 0;
  double iris_ms = 0;  // locating both irises again, as the tracker does each frame
  for (int t = 0; t < spec.frames; ++t) {
    cv::Mat frame(spec.size, CV_8UC3, cv::Scalar(120, 130, 140));
    testing::Camera camera;
    camera.scale = spec.scale;
    camera.centre = {spec.size.width / 2.0, spec.size.height / 2.0};
    auto expression = testing::ExpressionAt(spec, t);
    const Points truth = performer.Render(frame, testing::PoseAt(spec, t), expression, camera);
    const TrackResult r = tracker.Track(frame);
    if (const char* dir = std::getenv("RETARGET_BENCH_PICTURES"))
      WriteEyes(fmt::format("{}/eyes_{:03}.png", dir, t), frame, truth, r);
    if (!r.found) {
      ++lost;
      continue;
    }
    {
      cv::Mat gray;
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      const auto start = std::chrono::steady_clock::now();
      for (int e = 0; e < 2; ++e) LocateIris(gray, PickPoints(r.points, layout.eyes[e]));
      iris_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count();
    }
    const double iod = testing::EyeDistance68(truth);
    eye.Add(EyeOpening(r.points) / iod, EyeOpening(truth) / iod);
    brow.Add(BrowHeight(r.points) / iod, BrowHeight(truth) / iod);
    if (expression["blink"] > 0.3) continue;  // the lids cover the iris
    ++open_frames;
    cv::Point2d sum(0, 0);
    int n = 0;
    for (int e = 0; e < 2; ++e)
      if (r.irises[e].found())
        sum += GazeInEye(r.irises[e].centre, PickPoints(r.points, layout.eyes[e])), ++n;
    if (n == 0) {
      ++no_iris;
      continue;
    }
    gaze_x.Add(sum.x / n, expression["gaze_x"] / eye_mm);
    gaze_y.Add(sum.y / n, expression["gaze_y"] / eye_mm);
  }
  fmt::print("{} frames of the generated performer blinking, raising its brows, looking about\n",
             spec.frames);
  fmt::print("{:<14} {:>15}\n", "tracked", "amp / corr");
  fmt::print("{:<14} {:>15}   still jitter {:.4f} of the eyes' distance\n", "eye opening",
             eye.Row(), eye.StillJitter());
  fmt::print("{:<14} {:>15}   still jitter {:.4f}\n", "brow height", brow.Row(),
             brow.StillJitter());
  fmt::print("{:<14} {:>15}\n", "gaze across", gaze_x.Row());
  fmt::print("{:<14} {:>15}\n", "gaze up-down", gaze_y.Row());
  fmt::print("lost {} frames; no iris in {} of {} open-eyed frames\n", lost, no_iris, open_frames);
  fmt::print("the irises cost {:.2f} ms a frame\n", iris_ms / std::max(1, spec.frames - lost));
}

int main(int argc, char** argv) {
  g_args.assign(argv + 1, argv + argc);
  return testing::RunTestCases(argv[0]);
}
