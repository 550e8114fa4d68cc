// Nine points through the video job, on generated faces with ground truth (issue 38; the
// real clips' figures are build/tests/few_points_bench): a rig of five photos of one
// generated head (neutral front and turned each way, a smile, an open mouth), self-reenacted
// through `--track-file` at poses and expressions none of its photos has, with only the nine
// points the paper marks (eye corners, nose base, mouth corners, jaw ends; the rest -1 -1),
// or with all of them. The peer: the rig photo nearest in yaw warped by a thin-plate spline
// through the same nine points. Measured against the truth inside the face.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>

#include "stages/track/track_io.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"

namespace retarget {
using namespace testing;

namespace {

// The bars: nine points at least 1 dB above the spline, within 1.5 dB of all points.
constexpr double kGainOverSplineDb = 1.0, kFromAllPointsDb = 1.5;
constexpr int kHold = 8;  // each view held: the job smooths pose and expression over time
const cv::Size kSize{640, 480};

struct View {
  cv::Mat image;
  Points points;
  HeadAngles pose;
};

View Render(const FaceGenerator& face, const HeadAngles& pose, const FaceGenerator::Weights& w,
            double scale, cv::Point2d centre) {
  View v{cv::Mat(kSize, CV_8UC3), {}, pose};
  cv::randu(v.image, cv::Scalar(95, 100, 105), cv::Scalar(125, 130, 135));
  Camera camera;
  camera.scale = scale, camera.centre = centre, camera.focal_mm = 1500;  // a portrait's distance
  v.points = face.Render(v.image, pose, w, camera);
  return v;
}

}  // namespace

TEST_CASE("Nine marked points drive the video job better than a spline, near all points",
          "[cli][few_points]") {
  const FaceGenerator head(3);
  TempDir dir;
  // The rig: five photos, as a user would take them.
  struct Photo {
    std::string file, expression;
    HeadAngles pose;
    FaceGenerator::Weights weights;
  };
  const std::vector<Photo> photos = {{"neutral_front", "neutral", {0, 0, 0}, {{"neutral", 1}}},
                                     {"neutral_left", "neutral", {-25, 0, 0}, {{"neutral", 1}}},
                                     {"neutral_right", "neutral", {25, 0, 0}, {{"neutral", 1}}},
                                     {"smile", "smile", {0, 0, 0}, {{"smile", 1}}},
                                     {"open", "open", {0, 0, 0}, {{"open", 1}}}};
  const fs::path rig_dir = dir.path() / "rig";
  fs::create_directories(rig_dir);
  std::ofstream yaml(rig_dir / "rig.yaml");
  yaml << "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\n"
       << "expressions: [neutral, smile, open]\nimages:\n";
  std::vector<View> rig;
  for (const Photo& p : photos) {
    rig.push_back(Render(head, p.pose, p.weights, 2.0, {320, 240}));
    REQUIRE(cv::imwrite((rig_dir / (p.file + ".png")).string(), rig.back().image));
    WritePts((rig_dir / (p.file + ".pts")).string(), rig.back().points, 0);
    yaml << "  - {file: " << p.file << ".png, expression: " << p.expression << "}\n";
  }
  yaml.close();

  // The driving views: poses and expressions between the photos', larger in the frame. The
  // generated head opens its jaw with the mouth's corners in place, which the nine points do
  // not see (no chin, no lips): such a view is held to the spline's bar only.
  struct DrivingView {
    HeadAngles pose;
    FaceGenerator::Weights weights;
    bool seen_by_nine;
  };
  const std::vector<DrivingView> views = {
      {{0, 0, 0}, {{"neutral", 0.5}, {"smile", 0.5}}, true},
      {{12, -6, 4}, {{"neutral", 0.6}, {"open", 0.4}}, false},
      {{-18, 8, -3}, {{"neutral", 1.0}}, true},
      {{20, 5, 0}, {{"neutral", 0.3}, {"smile", 0.7}}, true},
      {{-10, -4, 2}, {{"neutral", 0.5}, {"open", 0.3}, {"smile", 0.2}}, false},
      {{8, 6, -2}, {{"neutral", 0.2}, {"smile", 0.8}}, true}};
  std::vector<View> truth;
  std::ofstream few(dir / "few.jsonl"), all(dir / "all.jsonl");
  int t = 0;
  for (const auto& [pose, weights, seen] : views) {
    truth.push_back(Render(head, pose, weights, 2.3, {330, 250}));
    for (int i = 0; i < kHold; ++i, ++t) {
      char name[32];
      std::snprintf(name, sizeof name, "f%03d.png", t);
      REQUIRE(cv::imwrite(dir / name, truth.back().image));
      few << FormatTrackLine({t, PaperMarked(truth.back().points), 1.0}) << "\n";
      all << FormatTrackLine({t, truth.back().points, 1.0}) << "\n";
    }
  }
  few.close(), all.close();
  Ffmpeg({"-framerate", "30", "-i", dir / "f%03d.png", "-c:v", "ffv1", dir / "drive.mkv"});

  const auto drawn_with = [&](const std::string& track) {
    const std::string out = dir / (track + ".mkv"), report = dir / (track + ".report.jsonl");
    const CommandResult r =
        RunRetarget({"-q", "--input", dir / "drive.mkv", "--rig", rig_dir.string(), "--track-file",
                     dir / (track + ".jsonl"), "--set", "fit.mode=absolute", "--set",
                     "encode.codec=ffv1", "--report", report, "-o", out});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    // Every frame drawn: a frame shown unchanged would match the truth perfectly.
    for (const std::string& line : ReadLines(report)) {
      INFO(line.substr(0, 60));
      REQUIRE(line.find("\"status\": \"ok\"") != std::string::npos);
    }
    const std::vector<cv::Mat> frames = DecodeWithFfmpeg(out);
    REQUIRE(frames.size() == truth.size() * kHold);
    return frames;
  };
  const std::vector<cv::Mat> from_few = drawn_with("few"), from_all = drawn_with("all");
  // Mean PSNR over the views: all of them, and those whose expression the nine points see.
  double ours = 0, spline = 0, ours_seen = 0, known_seen = 0;
  int seen = 0;
  std::printf("%-24s %9s %9s %9s\n", "view (yaw pitch)", "9 points", "all", "TPS 9");
  for (size_t v = 0; v < truth.size(); ++v) {
    const cv::Mat region = FaceRegion(truth[v].points, kSize);
    const size_t last = (v + 1) * kHold - 1;  // each hold's last frame: settled
    const View* nearest = &rig.front();
    for (const View& photo : rig)
      if (std::abs(photo.pose.yaw_deg - truth[v].pose.yaw_deg) <
          std::abs(nearest->pose.yaw_deg - truth[v].pose.yaw_deg))
        nearest = &photo;
    const cv::Mat warped = WarpThinPlate(nearest->image, PaperMarked(nearest->points),
                                         PaperMarked(truth[v].points), kSize);
    const double a = Psnr(from_few[last], truth[v].image, region),
                 b = Psnr(from_all[last], truth[v].image, region),
                 c = Psnr(warped, truth[v].image, region);
    std::printf("yaw %+4.0f pitch %+3.0f%s %9.2f %9.2f %9.2f\n", truth[v].pose.yaw_deg,
                truth[v].pose.pitch_deg, views[v].seen_by_nine ? "      " : " (jaw)", a, b, c);
    ours += a, spline += c;
    if (views[v].seen_by_nine) ours_seen += a, known_seen += b, ++seen;
  }
  ours /= double(truth.size()), spline /= double(truth.size());
  ours_seen /= seen, known_seen /= seen;
  std::printf("mean: 9 points %.2f, TPS %.2f; where the nine see the expression: %.2f, all %.2f\n",
              ours, spline, ours_seen, known_seen);
  CHECK(ours >= spline + kGainOverSplineDb);
  CHECK(ours_seen >= known_seen - kFromAllPointsDb);
}

}  // namespace retarget
