// Writes the bundled example from the synthetic face generator (no real photos):
//   make_example OUT_FOLDER
// OUT_FOLDER/subject/   a rig: neutral, smile and open mouth, each at yaw -20 and +20
// OUT_FOLDER/reference.mp4   a different generated performer, 640x480, 4 s at 30 fps, turning
//                            and changing expression, with a tone as sound
// The test helpers check with Catch, so the work runs as one test case.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "stages/rig/pts_io.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"

namespace fs = std::filesystem;
using namespace retarget;
using namespace retarget::testing;

namespace {
std::string g_out;

// A soft studio background with a little texture.
cv::Mat Background(cv::Size size, int seed) {
  cv::Mat image(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(uchar(120 + y / 8), uchar(130 + x / 12), uchar(110 + (x + y) / 20));
  cv::Mat noise(size, CV_8UC3);
  cv::RNG(seed).fill(noise, cv::RNG::UNIFORM, 0, 12);
  return image + noise;
}
}  // namespace

TEST_CASE("make the example") {
  const fs::path out(g_out);
  const fs::path subject = out / "subject";
  fs::create_directories(subject);
  const FaceGenerator person(1);
  std::ofstream yaml(subject / "rig.yaml");
  yaml << "# A generated subject (tests/testing/face_generator.cc); regenerate with "
          "scripts/make-example\n"
          "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\n"
          "expressions: [neutral, smile, open]\nimages:\n";
  for (const char* expression : {"neutral", "smile", "open"}) {
    for (const auto& [side, yaw] : {std::pair<const char*, double>{"left", -20}, {"right", 20}}) {
      const std::string name = std::string(expression) + "_" + side;
      cv::Mat image = Background({360, 400}, 3);
      FaceGenerator::Weights w;
      if (std::string(expression) != "neutral") w[expression] = 1.0;
      const Points points = person.Render(image, {yaw, 0, 0}, w, {1.7, {180, 200}, 0});
      REQUIRE(cv::imwrite((subject / (name + ".png")).string(), image));
      WritePts((subject / (name + ".pts")).string(), points, 0);
      yaml << "  - {file: " << name << ".png, expression: " << expression << "}\n";
    }
  }
  yaml.close();
  // The performer: another identity, turning and changing expression.
  const FaceGenerator performer(7);
  TempDir frames;
  const int n = 120;
  for (int t = 0; t < n; ++t) {
    const double s = t / 30.0;
    cv::Mat image = Background({640, 480}, 5);
    FaceGenerator::Weights w;
    w["smile"] = std::max(0.0, std::sin(1.6 * s));
    w["open"] = std::max(0.0, -std::sin(1.6 * s)) * 0.8;
    const HeadAngles pose{25 * std::sin(0.9 * s), 6 * std::sin(1.3 * s + 1), 4 * std::sin(0.7 * s)};
    performer.Render(image, pose, w, {2.0, {320 + 40 * std::sin(0.5 * s), 250}, 0});
    char name[32];
    std::snprintf(name, sizeof(name), "f%04d.png", t);
    REQUIRE(cv::imwrite(frames / name, image));
  }
  Ffmpeg({"-framerate", "30",
          "-i",         frames / "f%04d.png",
          "-f",         "lavfi",
          "-i",         "sine=frequency=220:sample_rate=48000",
          "-t",         "4",
          "-c:v",       "libx264",
          "-crf",       "23",
          "-pix_fmt",   "yuv420p",
          "-c:a",       "aac",
          "-b:a",       "64k",
          "-shortest",  (out / "reference.mp4").string()});
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_example OUT_FOLDER\n");
    return 2;
  }
  g_out = argv[1];
  char* self[] = {argv[0], nullptr};
  return Catch::Session().run(1, self);
}
