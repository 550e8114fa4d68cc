// The synthetic face generator (tests/testing/face_generator) and the bundled example made
// with it.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include "stages/track/landmark_detector.h"
#include "tests/testing/bench_cases.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

namespace {
// The far side's outline of a turned generated head: the most its edge bends from row to
// row (measured 1; the saw of dropped grid cells reached 4).
constexpr double kOutlineBendPx = 2.0;
// The example's mouth: its neutral weight where the performer rests, at least (median over
// those frames; 0.86 measured, 0.72 when its rest came from another pass over the clip than
// the run's); the open and smile weights at their peaks (0.8 and 1 in the performer; 0.68
// and 0.92 measured).
constexpr double kRestingNeutral = 0.8, kPeakWeight = 0.4;
}  // namespace

TEST_CASE("Generated faces are found by dlib, with the true points on them", "[generator]") {
  const LandmarkDetector68 detector;
  for (unsigned seed : {1u, 7u}) {
    const FaceGenerator face(seed);
    for (const auto& [yaw, expression] : std::vector<std::pair<double, std::string>>{
             {0, "neutral"}, {25, "smile"}, {-25, "open"}, {10, "brows"}}) {
      INFO("seed " << seed << " yaw " << yaw << " " << expression);
      cv::Mat image(360, 320, CV_8UC3, cv::Scalar(120, 140, 110));
      FaceGenerator::Weights w;
      if (expression != "neutral") w[expression] = 1.0;
      const Points truth = face.Render(image, {yaw, 4, 0}, w, {1.5, {160, 170}, 0});
      const auto boxes = detector.DetectFaces(image, 800, LandmarkDetector68::Effort::kHarder);
      REQUIRE(boxes.size() == 1);
      // dlib's points land near the truth (the jaw excepted: dlib follows the silhouette).
      const Points got = detector.Landmarks(image, boxes[0]);
      double sum = 0;
      for (int k = 17; k < 68; ++k) sum += cv::norm(got[k] - truth[k]);
      CHECK(sum / 51 < 10.0);  // px on a face ~200 px wide: the 5% the real photos meet
    }
  }
  // Expressions change the texture as well as the shape: the open mouth is dark inside.
  const FaceGenerator face(1);
  cv::Mat closed(360, 320, CV_8UC3, cv::Scalar::all(128)), open = closed.clone();
  const Points p = face.Render(closed, {}, {}, {1.5, {160, 170}, 0});
  face.Render(open, {}, {{"open", 1.0}}, {1.5, {160, 170}, 0});
  const cv::Point mouth((p[62] + p[66]) * 0.5);
  CHECK(cv::mean(open(cv::Rect(mouth - cv::Point(3, 2), cv::Size(6, 4))))[2] <
        cv::mean(closed(cv::Rect(mouth - cv::Point(3, 2), cv::Size(6, 4))))[2] - 40);
}

TEST_CASE("A turned generated head has a smooth outline, not a saw", "[generator]") {
  // Along the far side's outline, row by row, the edge's x bends as a curve does: a cell of
  // the face's grid dropped at the outline shows as a tooth (the second difference of the
  // edge's x reached several pixels every few rows).
  const FaceGenerator face(7);
  const cv::Scalar background(120, 130, 110);
  cv::Mat image(480, 640, CV_8UC3, background);
  const Points p = face.Render(image, {25, -5, 3}, {}, {2.0, {320, 250}, 0});
  std::vector<double> edge;
  for (int y = int(p[2].y); y < int(p[6].y); ++y) {
    const cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    int x = 0;
    while (x < image.cols && cv::norm(cv::Vec3d(row[x]) -
                                      cv::Vec3d(background[0], background[1], background[2])) < 40)
      ++x;
    edge.push_back(x);
  }
  REQUIRE(edge.size() > 30);
  double bend = 0;
  for (size_t i = 1; i + 1 < edge.size(); ++i)
    bend = std::max(bend, std::abs(edge[i + 1] - 2 * edge[i] + edge[i - 1]));
  CHECK(bend <= kOutlineBendPx);
}

TEST_CASE("The bundled example is a valid rig and clip", "[generator][cli]") {
  const std::string examples = SourceDir() + "/examples";
  const CommandResult r = RunRetarget({"rig", "check", examples + "/subject"});
  INFO(r.out << r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("7 photos, 3 expressions (neutral, smile, open)") != std::string::npos);
  CHECK(r.out.find("warning") == std::string::npos);  // three poses: angles from factorization
  const VideoProbe clip = Probe(examples + "/reference.mp4");
  CHECK(clip.width == 640);
  CHECK(clip.height == 480);
  CHECK(clip.frame_times.size() == 120);
  CHECK(clip.audio_streams == 1);
}

TEST_CASE(
    "The bundled example runs with no warning, its subject resting and moving with the "
    "performer",
    "[generator][cli]") {
  const std::string examples = SourceDir() + "/examples";
  TempDir dir;
  const CommandResult r =
      RunRetarget({"--input", examples + "/reference.mp4", "--rig", examples + "/subject", "-o",
                   dir / "out.mp4", "--report", dir / "frames.jsonl"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("120 frames (120 ok)") != std::string::npos);
  // Its rig fixes the angles, covers the turns and the expressions: no warning at all.
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);) {
    INFO(line);
    CHECK(line.find("warning") == std::string::npos);
  }
  // The performer (tests/testing/make_example.cc) smiles over 0.5-1.9 s and opens the mouth
  // over 2.3-3.7 s (at most 0.8); between and around, the mouth rests.
  std::vector<double> resting, open_peak, smile_peak;
  for (const std::string& line : ReadLines(dir / "frames.jsonl")) {
    const auto frame = nlohmann::json::parse(line);
    const double s = frame["time_s"].get<double>();
    const auto& mouth = frame["regions"]["mouth"];
    if (s <= 0.5 || (s >= 1.9 && s <= 2.3) || s >= 3.7) resting.push_back(mouth["neutral"]);
    if (std::abs(s - 3.0) <= 0.2) open_peak.push_back(mouth["open"]);
    if (std::abs(s - 1.2) <= 0.2) smile_peak.push_back(mouth["smile"]);
  }
  REQUIRE(resting.size() > 30);
  CHECK(Median(resting) >= kRestingNeutral);
  CHECK(Median(open_peak) >= kPeakWeight);
  CHECK(Median(smile_peak) >= kPeakWeight);
}

TEST_CASE("The documentation's pictures show the example as it is", "[generator][docs]") {
  // scripts/make-example makes them; a changed example without them fails here.
  const std::string pictures = SourceDir() + "/docs/pictures/";
  const cv::Mat strip = cv::imread(pictures + "example_strip.jpg");
  const cv::Mat plot = cv::imread(pictures + "example_plot.png");
  REQUIRE(!strip.empty());
  REQUIRE(!plot.empty());
  CHECK(fs::file_size(pictures + "example_strip.jpg") +
            fs::file_size(pictures + "example_plot.png") <
        1000000);
  // The top row: the example clip's frames 0, 30, 60 and 90, 200 px wide each.
  const auto frames = DecodeWithFfmpeg(SourceDir() + "/examples/reference.mp4");
  REQUIRE(frames.size() == 120);
  const int w = 200, h = strip.rows / 2;
  REQUIRE(strip.cols == 4 * w);
  for (int i = 0; i < 4; ++i) {
    INFO("frame " << 30 * i);
    cv::Mat tile;
    cv::resize(frames[30 * i], tile, {w, h}, 0, 0, cv::INTER_AREA);
    CHECK(cv::PSNR(tile, strip(cv::Rect(i * w, 0, w, h))) > 28);
  }
  std::ifstream readme(SourceDir() + "/README.md");
  const std::string text((std::istreambuf_iterator<char>(readme)),
                         std::istreambuf_iterator<char>());
  CHECK(text.find("docs/pictures/example_strip.jpg") != std::string::npos);
  CHECK(text.find("docs/pictures/example_plot.png") != std::string::npos);
}

}  // namespace retarget
