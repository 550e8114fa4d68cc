#include "tests/testing/ground_truth.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <random>

#include "stages/rig/pts_io.h"
#include "stages/track/track_io.h"
#include "tests/testing/helpers.h"

namespace retarget::testing {
namespace {

double Seconds(const ClipSpec& spec, int t) {
  const size_t slash = spec.rate.find('/');
  const double rate = slash == std::string::npos ? std::stod(spec.rate)
                                                 : std::stod(spec.rate.substr(0, slash)) /
                                                       std::stod(spec.rate.substr(slash + 1));
  return t / rate;
}

cv::Mat Backdrop(cv::Size size) {
  cv::Mat image(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(uchar(100 + 60 * y / size.height), uchar(120 + 50 * x / size.width), 115);
  return image;
}

Camera CameraAt(const ClipSpec& spec, int t) {
  const double s = Seconds(spec, t);
  Camera c;
  c.scale = spec.scale;
  c.focal_mm = spec.focal_mm;
  c.centre = {spec.size.width * (0.5 + 0.08 * std::sin(0.7 * s)), spec.size.height * 0.52};
  if (t >= spec.gap_from && t < spec.gap_to)
    c.centre.x = -10.0 * spec.size.width;  // left the frame
  return c;
}

}  // namespace

HeadAngles PoseAt(const ClipSpec& spec, int t) {
  const double s = Seconds(spec, t);
  return {spec.yaw_offset + spec.yaw_amplitude * std::sin(1.1 * s), 8 * std::sin(0.8 * s + 0.7),
          5 * std::sin(0.6 * s + 0.3)};
}

FaceGenerator::Weights ExpressionAt(const ClipSpec& spec, int t) {
  if (!spec.expressions) return {};
  const double s = Seconds(spec, t);
  switch (spec.path_kind) {
    case ExpressionPath::kStandard:
      return {{"smile", std::max(0.0, std::sin(1.7 * s))},
              {"open", 0.8 * std::max(0.0, -std::sin(1.7 * s))}};
    case ExpressionPath::kStartsSmiling:
      return {{"smile",
               std::max(1.0 - s, 0.0) + 0.4 * std::pow(std::max(0.0, std::sin(2.1 * s - 3)), 2)}};
    case ExpressionPath::kTalking: {  // syllables: open 0..0.7, now and then a little smile
      const double syllable = 0.5 - 0.5 * std::cos(2 * M_PI * 3.1 * s);
      const double phrase = 0.6 + 0.4 * std::sin(0.9 * s);
      return {{"open", 0.7 * syllable * phrase},
              {"smile", 0.25 * std::max(0.0, std::sin(0.7 * s + 1))}};
    }
    case ExpressionPath::kBlinking:  // 5-frame-ish blinks, brows up for about a second
    case ExpressionPath::kLookingAbout: {
      const double phase = std::fmod(s, 1.3);
      const double blink = spec.path_kind == ExpressionPath::kLookingAbout ? 0.0
                           : phase < 0.17 ? std::sin(M_PI * phase / 0.17)
                                          : 0.0;
      // The eyes look aside (up to 3 mm, about a third of the way to a corner) and a little
      // up and down, slowly, with a quick glance now and then.
      const double glance = std::fmod(s, 2.9) < 0.4 ? 1.5 : 0.0;
      // The brows raised for about a second, and between raises knitted in a frown.
      return {{"blink", blink},
              {"brows", std::pow(std::max(0.0, std::sin(1.3 * s - 1)), 3)},
              {"knit", std::pow(std::max(0.0, -std::sin(1.3 * s - 1)), 3)},
              {"gaze_x", 3.0 * std::sin(0.8 * s) - glance},
              {"gaze_y", 1.2 * std::sin(1.9 * s + 0.5)}};
    }
  }
  return {};
}

void WriteGroundTruthClip(const std::filesystem::path& folder, const ClipSpec& spec) {
  std::filesystem::create_directories(folder);
  const FaceGenerator performer(spec.performer_seed), subject(spec.subject_seed);
  TempDir frames;
  std::ofstream track(folder / "track.jsonl"), truth(folder / "truth.jsonl");
  for (int t = 0; t < spec.frames; ++t) {
    const HeadAngles pose = PoseAt(spec, t);
    const FaceGenerator::Weights expression = ExpressionAt(spec, t);
    const Camera camera = CameraAt(spec, t);
    cv::Mat reference = Backdrop(spec.size);
    if (spec.second_person) {
      Camera beside = camera;
      beside.centre = {spec.size.width * 0.97, spec.size.height * 0.55};
      RenderBystander(reference, beside);
    }
    const Points performer_points = performer.Render(reference, pose, expression, camera);
    cv::Mat expected = reference.clone();
    const Points subject_points = subject.Render(expected, pose, expression, camera);
    const bool visible = !(t >= spec.gap_from && t < spec.gap_to);
    if (visible) track << FormatTrackLine({t, performer_points, 1.0, pose, {}}) << "\n";
    std::string weights;
    for (const char* name : {"smile", "open", "brows", "knit", "blink", "gaze_x", "gaze_y"}) {
      const auto it = expression.find(name);
      weights += fmt::format("{}\"{}\": {:.4f}", weights.empty() ? "" : ", ", name,
                             it == expression.end() ? 0.0 : it->second);
    }
    TrackedFace line{t, visible ? subject_points : Points(), 1.0, pose, {}};
    std::string text = FormatTrackLine(line);
    text.insert(text.size() - 1, fmt::format(", \"visible\": {}, \"expression\": {{{}}}",
                                             visible ? "true" : "false", weights));
    truth << text << "\n";
    cv::imwrite(frames / fmt::format("r{:05}.png", t), reference);
    cv::imwrite(frames / fmt::format("e{:05}.png", t), expected);
  }
  const std::string seconds = fmt::format("{:.4f}", Seconds(spec, spec.frames));
  Ffmpeg({"-framerate", spec.rate, "-i",        frames / "r%05d.png",
          "-f",         "lavfi",   "-i",        "sine=frequency=260:sample_rate=48000",
          "-t",         seconds,   "-c:v",      "libx264",
          "-crf",       "12",      "-pix_fmt",  "yuv420p",
          "-c:a",       "aac",     "-shortest", (folder / "ref.mp4").string()});
  Ffmpeg({"-framerate", spec.rate, "-i", frames / "e%05d.png", "-c:v", "ffv1", "-pix_fmt", "bgr0",
          (folder / "truth.mkv").string()});
}

void WriteGeneratedRig(const std::filesystem::path& folder, unsigned seed, double scale,
                       RigPhotos photos) {
  std::filesystem::create_directories(folder);
  const FaceGenerator person(seed);
  std::vector<std::pair<std::string, HeadAngles>> poses = {{"left", {-20, 0, 0}},
                                                           {"right", {20, 0, 0}}};
  if (photos == RigPhotos::kThreePoses) poses.push_back({"up", {0, 12, 0}});
  if (photos == RigPhotos::kOnePortrait) poses = {{"front", {0, 0, 0}}};
  std::vector<std::string> expressions = {"neutral", "smile", "open"};
  if (photos == RigPhotos::kTwoNeutral || photos == RigPhotos::kOnePortrait)
    expressions = {"neutral"};
  std::ofstream yaml(folder / "rig.yaml");
  yaml << "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\n"
       << "expressions: [" << fmt::format("{}", fmt::join(expressions, ", ")) << "]\nimages:\n";
  for (const std::string& expression : expressions)
    for (const auto& [side, pose] : poses) {
      const std::string name = expression + "_" + side;
      const cv::Size size(int(150 * scale * 1.2), int(240 * scale * 1.1));
      cv::Mat image = Backdrop(size);
      FaceGenerator::Weights w;
      if (expression != "neutral") w[expression] = 1.0;
      const Points points =
          person.Render(image, pose, w, {scale, {size.width / 2.0, size.height / 2.0}, 0});
      cv::imwrite((folder / (name + ".png")).string(), image);
      WritePts((folder / (name + ".pts")).string(), points, 0);
      yaml << "  - {file: " << name << ".png, expression: " << expression << "}\n";
    }
}

}  // namespace retarget::testing
