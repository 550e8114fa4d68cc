// The synthetic face generator (tests/testing/face_generator) and the bundled example made
// with it.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <iterator>
#include <sstream>

#include "stages/track/landmark_detector.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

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
      const auto boxes = detector.DetectFaces(image, 800, true);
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

TEST_CASE("The bundled example runs: no warning about its own rig or clip", "[generator][cli]") {
  const std::string examples = SourceDir() + "/examples";
  TempDir dir;
  const CommandResult r = RunRetarget({"--input", examples + "/reference.mp4", "--rig",
                                       examples + "/subject", "-o", dir / "out.mp4"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("120 frames (120 ok)") != std::string::npos);
  // Its rig fixes the angles and covers the turns; the fit's expression weights still press on
  // their bound in some frames (README, Limits), the one warning left.
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (line.find("warning") != std::string::npos)
      CHECK(line.find("needed expression weights beyond the rig's photos") != std::string::npos);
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
