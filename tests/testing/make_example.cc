// The synthetic ground-truth generator's command line (no real photos are used):
//   make_example OUT_FOLDER                 the bundled example (below)
//   make_example truth OUT_FOLDER [key=value...]
//       a ground-truth clip (tests/testing/ground_truth.h: ref.mp4, track.jsonl, truth.jsonl,
//       truth.mkv) and the subject's rig in OUT_FOLDER/rig; keys: size=WxH, rate=30000/1001,
//       frames=N, scale=px_per_mm, focal_mm=F (0: orthographic), gap=A-B (no face in frames
//       A..B-1), path_seed=S (a random smooth path), performer=SEED, subject=SEED,
//       expressions=0|1|standard|starts_smiling|talking|blinking, third_pose=0|1
// The bundled example:
// OUT_FOLDER/subject/   a rig: neutral, smile and open mouth, each at yaw -20 and +20, and
//                        the neutral face from the front
// OUT_FOLDER/reference.mp4   a different generated performer, 640x480, 4 s at 30 fps, turning
//                            and changing expression, with a tone as sound
// The test helpers check with Catch, so the work runs as one test case (catch_runner.h).
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "stages/rig/pts_io.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/ground_truth.h"
#include "tests/testing/helpers.h"

namespace fs = std::filesystem;
using namespace retarget;
using namespace retarget::testing;

namespace {
std::string g_out;
std::vector<std::string> g_truth_args;  // set for the truth mode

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

TEST_CASE("make a ground-truth clip") {
  if (g_truth_args.empty()) return;
  ClipSpec spec;
  bool third_pose = false;
  for (const auto& kv : g_truth_args) {
    const size_t eq = kv.find('=');
    REQUIRE(eq != std::string::npos);
    const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    if (k == "size")
      spec.size = {std::stoi(v), std::stoi(v.substr(v.find('x') + 1))};
    else if (k == "rate")
      spec.rate = v;
    else if (k == "frames")
      spec.frames = std::stoi(v);
    else if (k == "scale")
      spec.scale = std::stod(v);
    else if (k == "focal_mm")
      spec.focal_mm = std::stod(v);
    else if (k == "gap")
      spec.gap_from = std::stoi(v), spec.gap_to = std::stoi(v.substr(v.find('-') + 1));
    else if (k == "path_seed")
      spec.path_seed = unsigned(std::stoul(v));
    else if (k == "performer")
      spec.performer_seed = unsigned(std::stoul(v));
    else if (k == "subject")
      spec.subject_seed = unsigned(std::stoul(v));
    else if (k == "expressions") {
      spec.expressions = v != "0";
      if (v == "starts_smiling") spec.path_kind = ExpressionPath::kStartsSmiling;
      if (v == "talking") spec.path_kind = ExpressionPath::kTalking;
      if (v == "blinking") spec.path_kind = ExpressionPath::kBlinking;
    } else if (k == "third_pose")
      third_pose = v != "0";
    else
      FAIL("unknown key " + k);
  }
  WriteGroundTruthClip(g_out, spec);
  WriteGeneratedRig(fs::path(g_out) / "rig", spec.subject_seed, spec.scale,
                    third_pose ? RigPhotos::kThreePoses : RigPhotos::kTwoPoses);
}

TEST_CASE("make the example") {
  if (!g_truth_args.empty()) return;
  const fs::path out(g_out);
  const fs::path subject = out / "subject";
  fs::create_directories(subject);
  const FaceGenerator person(1);
  std::ofstream yaml(subject / "rig.yaml");
  yaml << "# A generated subject (tests/testing/face_generator.cc); regenerate with "
          "scripts/make-example\n"
          "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\n"
          "expressions: [neutral, smile, open]\nimages:\n";
  // Three poses of the neutral face (the factorization fixes the angles from three), two of
  // each expression.
  for (const char* expression : {"neutral", "smile", "open"}) {
    std::vector<std::pair<const char*, double>> poses{{"left", -20}, {"right", 20}};
    if (std::string(expression) == "neutral") poses.insert(poses.begin() + 1, {"front", 0});
    for (const auto& [side, yaw] : poses) {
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
    // At rest, a smile, at rest, an open mouth, at rest: as a performer does.
    auto bump = [&](double from, double to) {
      return s <= from || s >= to ? 0.0 : std::pow(std::sin(M_PI * (s - from) / (to - from)), 2);
    };
    FaceGenerator::Weights w;
    w["smile"] = bump(0.5, 1.9);
    w["open"] = 0.8 * bump(2.3, 3.7);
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
  if (argc >= 3 && std::string(argv[1]) == "truth") {
    g_out = argv[2];
    g_truth_args.assign(argv + 3, argv + argc);
    if (g_truth_args.empty()) g_truth_args.push_back("frames=60");
  } else if (argc == 2) {
    g_out = argv[1];
  } else {
    std::fprintf(stderr,
                 "usage: make_example OUT_FOLDER | make_example truth OUT_FOLDER [key=value...]\n");
    return 2;
  }
  return retarget::testing::RunTestCases(argv[0]);
}
