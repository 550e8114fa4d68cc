// The frame-accuracy regression suite: retarget on generated clips with ground truth
// (tests/testing/ground_truth.h), compared frame by frame. Bounds: thresholds.yaml beside
// this file. Prints a table: per run, frames, point RMS, pose error, face PSNR and SSIM,
// jitter.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <tuple>

#include "stages/rig/triangulation.h"
#include "stages/track/track_io.h"
#include "tests/testing/ground_truth.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"

namespace retarget {
using namespace testing;

namespace {

// The truth's blink weight past which its eyes count as shut.
constexpr double kShutBlink = 0.8;

struct Metrics {
  int frames = 0, compared = 0;
  double point_rms = 0, pose = 0, psnr = 0, ssim = 0, jitter = 0;
  double jaw_rms = 0;  // of the ibug68 jaw line alone (0..16), the outline of a turned head
  int worst_points_frame = -1, worst_psnr_frame = -1;  // named when a bound fails
  double worst_points = 0, worst_psnr = 1e9;
  // The report's gaze along the eyes against the truth's (the generator's irises moved in mm,
  // over the performer's eye width): correlation and amplitude, NaN where the truth holds
  // no gaze.
  double gaze_corr = NAN, gaze_amp = NAN;
  // SSIM over the eyes (a box around each true eye, half its width tall) in the frames where
  // the truth's eyes are nearly shut: an iris or white showing through a drawn blink lowers
  // it (SSIM rather than PSNR: the structure, less the skin's tone). NaN without such frames.
  double shut_eyes_ssim = NAN;
  // The brows' inner ends' distance (ibug68 21-22, over the eyes' distance), output against
  // truth: correlation and amplitude over the clip (a frown draws them together); NaN when
  // the truth's does not move.
  double knit_corr = NAN, knit_amp = NAN;
};

// The boxes around the two eyes of ibug68 points, each half the eye's width tall.
cv::Mat EyeBoxes(const Points& points, cv::Size size) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  for (int first : {36, 42}) {
    const cv::Point2d a = points[first], b = points[first + 3];
    const double width = cv::norm(b - a);
    const cv::Point2d centre = 0.5 * (a + b);
    cv::rectangle(mask,
                  cv::Rect(cv::Point(centre - cv::Point2d(0.6 * width, 0.25 * width)),
                           cv::Point(centre + cv::Point2d(0.6 * width, 0.25 * width))),
                  255, cv::FILLED);
  }
  return mask;
}

// The correlation of `a` and `b`, and the standard deviation of `a` over that of `b`.
std::pair<double, double> CorrelationAndRatio(const std::vector<double>& a,
                                              const std::vector<double>& b) {
  const double n = double(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i)
    sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma),
        sbb += (b[i] - mb) * (b[i] - mb);
  if (saa <= 0 || sbb <= 0) return {NAN, NAN};
  return {sab / std::sqrt(saa * sbb), std::sqrt(saa / sbb)};
}

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

double Number(const std::string& line, const std::string& key) {
  const size_t at = line.find("\"" + key + "\": ");
  return at == std::string::npos ? NAN : std::stod(line.substr(at + key.size() + 4));
}

// Runs retarget on a generated clip and compares with its truth.
Metrics Run(const std::string& name, const ClipSpec& spec, std::vector<std::string> extra,
            RigPhotos photos, std::vector<std::string>* statuses = nullptr) {
  TempDir dir;
  WriteGroundTruthClip(dir.path(), spec);
  WriteGeneratedRig(dir.path() / "rig", spec.subject_seed, spec.scale, photos);
  std::vector<std::string> args{"-q",
                                "--input",
                                dir / "ref.mp4",
                                "--rig",
                                dir / "rig",
                                "-o",
                                dir / "out.mkv",
                                "--report",
                                dir / "report.jsonl",
                                "--set",
                                "encode.codec=ffv1"};
  args.insert(args.end(), extra.begin(), extra.end());
  for (auto& a : args)
    if (a == "TRACK") a = dir / "track.jsonl";
  const CommandResult r = RunRetarget(args);
  INFO(name << ": " << r.err);
  REQUIRE(r.exit_code == 0);
  // Frame exact: count, times, rate; the sound kept. Times relative to the first frame:
  // Matroska cannot store the copied AAC's negative priming timestamps, so its muxer shifts
  // every stream by them (in sync; MP4 output keeps absolute times, see video_io_test).
  const VideoProbe pin = Probe(dir / "ref.mp4"), pout = Probe(dir / "out.mkv");
  REQUIRE(pout.frame_times.size() == pin.frame_times.size());
  for (size_t i = 0; i < pin.frame_times.size(); ++i) {
    INFO(name << ": frame " << i << " time");
    REQUIRE(pout.frame_times[i] - pout.frame_times[0] ==
            Approx(pin.frame_times[i] - pin.frame_times[0]).margin(1e-3));
  }
  CHECK(pout.r_frame_rate == pin.r_frame_rate);
  REQUIRE(pout.audio_streams == 1);
  const double frame_s =
      pin.frame_times.size() > 1 ? pin.frame_times[1] - pin.frame_times[0] : 0.04;
  CHECK(pout.audio_durations[0] == Approx(pin.audio_durations[0]).margin(frame_s));

  const auto report = Lines(dir / "report.jsonl");
  const auto truth = Lines(dir / "truth.jsonl");
  REQUIRE(report.size() == truth.size());
  const auto got_frames = DecodeWithFfmpeg(dir / "out.mkv");
  const auto want_frames = DecodeWithFfmpeg(dir / "truth.mkv");
  INFO("decoded " << got_frames.size() << " of out.mkv, " << want_frames.size()
                  << " of truth.mkv, truth lines " << truth.size() << ", report " << report.size());
  REQUIRE(got_frames.size() == truth.size());
  Metrics m;
  m.frames = static_cast<int>(truth.size());
  double sq = 0, jaw_sq = 0, pose = 0, psnr = 0, ssim = 0, jitter = 0;
  int points = 0, jaw_points = 0, jitter_n = 0;
  Points previous_error;
  std::vector<double> gaze_got, gaze_want;
  double shut_ssim = 0;
  int shut_frames = 0;
  std::vector<double> knit_got, knit_want;
  const auto inner_brows = [](const Points& p) {
    return cv::norm(p[22] - p[21]) / cv::norm(0.5 * (p[36] + p[39]) - 0.5 * (p[42] + p[45]));
  };
  const auto eyes_mm = FaceGenerator(spec.performer_seed).Landmarks({});
  const double eye_mm =
      0.5 * (cv::norm(eyes_mm[39] - eyes_mm[36]) + cv::norm(eyes_mm[45] - eyes_mm[42]));
  for (size_t i = 0; i < truth.size(); ++i) {
    const size_t at = report[i].find("\"status\": \"") + 11;
    const std::string status = report[i].substr(at, report[i].find('"', at) - at);
    if (statuses) statuses->push_back(status);
    const bool visible = truth[i].find("\"visible\": true") != std::string::npos;
    if (!visible || status != "ok") {
      previous_error.clear();
      continue;
    }
    const TrackedFace want = ParseTrackLine(truth[i], "truth");
    const TrackedFace got = ParseTrackLine(report[i], "report");
    Points error;
    double frame_sq = 0;
    for (size_t k = 0; k < want.points.size(); ++k) {
      error.push_back(got.points[k] - want.points[k]);
      sq += error.back().dot(error.back()), ++points;
      frame_sq += error.back().dot(error.back());
      if (k <= 16) jaw_sq += error.back().dot(error.back()), ++jaw_points;
    }
    const double frame_rms = std::sqrt(frame_sq / double(want.points.size()));
    knit_got.push_back(inner_brows(got.points));
    knit_want.push_back(inner_brows(want.points));
    if (frame_rms > m.worst_points) m.worst_points = frame_rms, m.worst_points_frame = int(i);
    if (!previous_error.empty()) {
      for (size_t k = 0; k < error.size(); ++k) {
        const cv::Point2d d = error[k] - previous_error[k];
        jitter += d.dot(d), ++jitter_n;
      }
    }
    previous_error = error;
    const size_t gaze_at = report[i].find("\"gaze\": [");
    if (const double want_mm = Number(truth[i], "gaze_x");
        std::isfinite(want_mm) && gaze_at != std::string::npos) {
      gaze_got.push_back(std::stod(report[i].substr(gaze_at + 9)));
      gaze_want.push_back(want_mm / eye_mm);
    }
    pose += (std::abs(Number(report[i], "yaw") - want.angles->yaw_deg) +
             std::abs(Number(report[i], "pitch") - want.angles->pitch_deg) +
             std::abs(Number(report[i], "roll") - want.angles->roll_deg)) /
            3;
    // The face inside its true outline.
    std::vector<cv::Point> outline;
    for (int k : Ibug68Outline()) outline.emplace_back(cv::Point(want.points[k]));
    cv::Mat mask = cv::Mat::zeros(got_frames[i].size(), CV_8U);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{outline}, 255);
    cv::erode(mask, mask, cv::Mat(), {-1, -1}, 3);
    const cv::Rect box = cv::boundingRect(mask) & cv::Rect(0, 0, mask.cols, mask.rows);
    if (box.area() < 100) continue;
    const double frame_psnr = Psnr(got_frames[i], want_frames[i], mask);
    if (Number(truth[i], "blink") > kShutBlink)
      shut_ssim += Ssim(got_frames[i], want_frames[i], EyeBoxes(want.points, mask.size())),
          ++shut_frames;
    psnr += frame_psnr;
    if (frame_psnr < m.worst_psnr) m.worst_psnr = frame_psnr, m.worst_psnr_frame = int(i);
    cv::Mat g1, g2;
    cv::cvtColor(got_frames[i](box), g1, cv::COLOR_BGR2GRAY);
    cv::cvtColor(want_frames[i](box), g2, cv::COLOR_BGR2GRAY);
    ssim += Ssim(g1, g2);
    ++m.compared;
  }
  REQUIRE(m.compared > 0);
  m.point_rms = std::sqrt(sq / std::max(1, points));
  m.jaw_rms = std::sqrt(jaw_sq / std::max(1, jaw_points));
  m.pose = pose / m.compared;
  m.psnr = psnr / m.compared;
  m.ssim = ssim / m.compared;
  m.jitter = std::sqrt(jitter / std::max(1, jitter_n));
  if (shut_frames > 0) m.shut_eyes_ssim = shut_ssim / shut_frames;
  if (Number(truth.front(), "knit") >= 0)
    std::tie(m.knit_corr, m.knit_amp) = CorrelationAndRatio(knit_got, knit_want);
  if (gaze_got.size() > 10)
    std::tie(m.gaze_corr, m.gaze_amp) = CorrelationAndRatio(gaze_got, gaze_want);
  return m;
}

void Check(const std::string& name, const Metrics& m) {
  static const YAML::Node bounds =
      YAML::LoadFile(SourceDir() + "/tests/regression/thresholds.yaml");
  const YAML::Node b = bounds[name];
  REQUIRE(b);
  fmt::print("{:<18} {:>6} {:>9} {:>8} {:>8} {:>8} {:>7} {:>9}\n", "run", "frames", "rms_px",
             "jaw_px", "pose_deg", "psnr_db", "ssim", "jitter_px");
  fmt::print("{:<18} {:>6} {:>9.3f} {:>8.2f} {:>8.2f} {:>8.2f} {:>7.3f} {:>9.3f}\n", name, m.frames,
             m.point_rms, m.jaw_rms, m.pose, m.psnr, m.ssim, m.jitter);
  INFO(name << ": worst point RMS " << m.worst_points << " px at frame " << m.worst_points_frame
            << ", worst face PSNR " << m.worst_psnr << " dB at frame " << m.worst_psnr_frame);
  CHECK(m.point_rms < b["point_rms_px"].as<double>());
  CHECK(m.pose < b["pose_deg"].as<double>());
  CHECK(m.psnr > b["face_psnr_db"].as<double>());
  CHECK(m.ssim > b["face_ssim"].as<double>());
  CHECK(m.jitter < b["jitter_px"].as<double>());
  if (b["shut_eyes_ssim"]) {
    fmt::print("{:<18} the eyes where the truth's are shut: SSIM {:.3f}\n", name, m.shut_eyes_ssim);
    CHECK(m.shut_eyes_ssim > b["shut_eyes_ssim"].as<double>());
  }
  if (b["knit_corr"]) {
    fmt::print("{:<18} the brows' inner ends: correlation {:.3f}, amplitude {:.3f}\n", name,
               m.knit_corr, m.knit_amp);
    CHECK(m.knit_corr > b["knit_corr"].as<double>());
    CHECK(m.knit_amp > b["knit_amp_min"].as<double>());
    CHECK(m.knit_amp < b["knit_amp_max"].as<double>());
  }
  if (b["gaze_corr"]) {
    fmt::print("{:<18} gaze along the eyes: correlation {:.3f}, amplitude {:.3f}\n", name,
               m.gaze_corr, m.gaze_amp);
    CHECK(m.gaze_corr > b["gaze_corr"].as<double>());
    CHECK(m.gaze_amp > b["gaze_amp_min"].as<double>());
    CHECK(m.gaze_amp < b["gaze_amp_max"].as<double>());
  }
}

}  // namespace

// One case a clip, so that CTest runs them side by side. The sanitized run keeps the first
// ([heavy]: tests/CMakeLists.txt).
TEST_CASE("Frame-accuracy regression: self-reenactment, exact points", "[regression]") {
  // Orthographic, exact points: the theory says exact.
  ClipSpec spec;
  spec.performer_seed = spec.subject_seed = 1;
  Check("self_exact", Run("self_exact", spec,
                          {"--track-file", "TRACK", "--set", "fit.mode=absolute", "--set",
                           "fit.pose_smoothing=0", "--set", "fit.expression_smoothing=0"},
                          RigPhotos::kThreePoses));
}

TEST_CASE("Frame-accuracy regression: another performer through the tracker",
          "[regression][heavy]") {
  // Perspective camera, the built-in tracker, NTSC rate.
  ClipSpec spec;
  spec.focal_mm = 600;
  spec.rate = "30000/1001";
  spec.path_seed = 3;  // a random smooth path
  Check("cross_tracker", Run("cross_tracker", spec, {}, RigPhotos::kTwoPoses));
}

TEST_CASE("Frame-accuracy regression: blinks and brows, and the gaze through the tracker",
          "[regression][heavy]") {
  // The performer blinks fully and raises the brows, given as exact points (dlib reads the
  // generated shut eye as open and slides its upper lid onto the brow): the subject's eyes
  // shut and its brows rise as the truth's. Then the performer looks about (no blinks)
  // through the built-in tracker: the subject's irises follow, drawn where the gaze puts
  // them, under the lids.
  ClipSpec spec;
  spec.path_kind = ExpressionPath::kBlinking;
  spec.size = {480, 360};
  spec.scale = 1.5;
  spec.frames = 90;
  spec.yaw_amplitude = 15;
  Check("blinks_exact", Run("blinks_exact", spec, {"--track-file", "TRACK"}, RigPhotos::kTwoPoses));
  {
    // The measure sees a blink: the same run with the subject's eyes held open (a neutral
    // expression track) falls below its bound.
    TempDir keys;
    std::ofstream(keys / "open.yaml") << "keys: [{frame: 0, neutral: 1.0}]\n";
    const Metrics open = Run("blinks_exact", spec,
                             {"--track-file", "TRACK", "--expression-track", keys / "open.yaml"},
                             RigPhotos::kTwoPoses);
    static const YAML::Node bounds =
        YAML::LoadFile(SourceDir() + "/tests/regression/thresholds.yaml");
    fmt::print("{:<18} the same, the eyes held open: SSIM {:.3f}\n", "blinks_exact",
               open.shut_eyes_ssim);
    CHECK(open.shut_eyes_ssim < bounds["blinks_exact"]["shut_eyes_ssim"].as<double>());
  }
  spec.path_kind = ExpressionPath::kLookingAbout;
  Check("gaze_tracker", Run("gaze_tracker", spec, {}, RigPhotos::kTwoPoses));
}

TEST_CASE("Frame-accuracy regression: a head turning to 45 degrees", "[regression][heavy]") {
  // Past about 30 degrees the far side's jaw goes behind the outline, which the tracker marks
  // instead: those points are flagged hidden and weigh little in the fit.
  ClipSpec spec;
  spec.yaw_amplitude = 45;
  Check("turned_head", Run("turned_head", spec, {}, RigPhotos::kTwoPoses));
}

TEST_CASE(
    "Frame-accuracy regression: a head turning to 50 degrees, and to 40 beside another person",
    "[regression][heavy]") {
  // Large pose through the whole job (the tracker holds the face as its far side turns
  // away); and the same turn, smaller, with another person at the frame's right edge, whom
  // the track must never slide onto (the frame is wider so that both fit).
  ClipSpec spec;
  spec.yaw_amplitude = 50;
  Check("turned_50", Run("turned_50", spec, {}, RigPhotos::kTwoPoses));
  spec.yaw_amplitude = 40;
  spec.size = {480, 270};
  spec.second_person = true;
  std::vector<std::string> statuses;
  Check("two_faces",
        Run("two_faces", spec, {"--set", "track.face=centre"}, RigPhotos::kTwoPoses, &statuses));
  CHECK(std::count(statuses.begin(), statuses.end(), "ok") == spec.frames);
}

TEST_CASE("Frame-accuracy regression: a head held at 60 degrees from its first frame",
          "[regression][heavy]") {
  // dlib's frontal detector never finds it (nor in the mirror): the track starts from the CNN
  // detector's box and five points, the mean face posed by them.
  ClipSpec spec;
  spec.yaw_offset = 60;
  spec.yaw_amplitude = 5;
  std::vector<std::string> statuses;
  Check("held_60", Run("held_60", spec, {}, RigPhotos::kTwoPoses, &statuses));
  CHECK(std::count(statuses.begin(), statuses.end(), "ok") == spec.frames);
}

TEST_CASE("Frame-accuracy regression: expression from keyframes", "[regression][heavy]") {
  // Expression from keyframes over the tracked pose.
  TempDir keys;
  std::ofstream(keys / "expr.yaml") << "keys: [{frame: 0, smile: 0.0}, {frame: 59, smile: 1.0}]\n";
  ClipSpec spec;
  spec.expressions = false;
  Check("expression_track", Run("expression_track", spec,
                                {"--expression-track", keys / "expr.yaml"}, RigPhotos::kTwoPoses));
}

TEST_CASE("Frame-accuracy regression: no neutral first frame", "[regression][heavy]") {
  // A performer who starts smiling, and one talking (the mouth opening about three times a
  // second): relative mode finds their rest in the clip.
  ClipSpec spec;
  spec.path_kind = ExpressionPath::kStartsSmiling;
  spec.frames = 90;
  Check("starts_smiling", Run("starts_smiling", spec, {}, RigPhotos::kThreePoses));
  spec.path_kind = ExpressionPath::kTalking;
  Check("talking", Run("talking", spec, {}, RigPhotos::kThreePoses));
}

TEST_CASE("Frame-accuracy regression: the rest found online, as a live run finds it",
          "[regression][heavy]") {
  // The same two performers in one pass (fit.rest: online): the rest from the frames seen so
  // far, the first ones smiling.
  ClipSpec spec;
  spec.path_kind = ExpressionPath::kStartsSmiling;
  spec.frames = 90;
  const std::vector<std::string> online{"--set", "fit.rest=online"};
  Check("online_starts_smiling",
        Run("online_starts_smiling", spec, online, RigPhotos::kThreePoses));
  spec.path_kind = ExpressionPath::kTalking;
  Check("online_talking", Run("online_talking", spec, online, RigPhotos::kThreePoses));
}

TEST_CASE("Frame-accuracy regression: the face leaves for a third of a second",
          "[regression][heavy]") {
  // Held, then found again.
  ClipSpec spec;
  spec.gap_from = 25, spec.gap_to = 35;
  std::vector<std::string> statuses;
  Check("face_leaves", Run("face_leaves", spec, {}, RigPhotos::kTwoPoses, &statuses));
  CHECK(statuses[20] == "ok");
  CHECK(statuses[30] == "held");
  CHECK(statuses[50] == "ok");
}

TEST_CASE("Frame-accuracy regression: a subject from one portrait, against the paper's two photos",
          "[regression][heavy]") {
  // One frontal neutral photo: the head turns by the mean face's depth and every expression
  // comes from the performer's motion. The same clip through two neutral photos at yaw -20
  // and +20 (the expressions from motion too): the portrait loses little to them.
  ClipSpec spec;
  spec.frames = 60;
  spec.yaw_amplitude = 20;
  const Metrics one = Run("one_portrait", spec, {}, RigPhotos::kOnePortrait);
  Check("one_portrait", one);
  const Metrics two = Run("one_portrait", spec, {}, RigPhotos::kTwoNeutral);
  fmt::print("{:<18} face PSNR {:.2f} dB from one portrait, {:.2f} dB from two photos\n",
             "one_portrait", one.psnr, two.psnr);
  CHECK(one.psnr > two.psnr - 2.0);
}

}  // namespace retarget
