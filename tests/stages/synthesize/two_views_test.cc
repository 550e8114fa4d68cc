// The paper's Fig. 5 experiment on generated faces with ground truth: a rig of two photos
// turned about +-30 degrees in a scheme of its own (60 of the iBUG points, declared custom),
// a third view given by nine marked points, the rest synthesized. Compared with the peer a
// user would otherwise reach for: the nearer photo warped by a thin-plate spline through the
// same nine points.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <fstream>

#include "stages/orient/head_orientation.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "stages/track/track_io.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"

namespace retarget {
using namespace testing;

namespace {

constexpr int kPoints = 60;  // the iBUG points without the inner lips
// The paper's bars: points below 0.7 of the peer's error, the face 1 dB and 0.03
// SSIM above it, nine points within 1.3 of all points' error.
constexpr double kPointRatio = 0.7, kPsnrGainDb = 1.0, kSsimGain = 0.03, kFewPointRatio = 1.3;

const cv::Size kSize{640, 480};

struct View {
  cv::Mat image;
  Points points;  // kPoints
  HeadAngles pose;
  std::string expression;  // the rig's name for it
};

View Generate(const FaceGenerator& face, const HeadAngles& pose, double scale, cv::Point2d at,
              const FaceGenerator::Weights& expression = {{"neutral", 1.0}}) {
  View v;
  v.image = cv::Mat(kSize, CV_8UC3);
  cv::randu(v.image, cv::Scalar(95, 100, 105), cv::Scalar(125, 130, 135));
  Camera camera;
  camera.scale = scale, camera.centre = at, camera.focal_mm = 1500;  // a portrait's distance
  const Points all = face.Render(v.image, pose, expression, camera);
  v.points.assign(all.begin(), all.begin() + kPoints);
  v.pose = pose;
  v.expression = expression.count("smile") ? "smile" : "neutral";
  return v;
}

double Rms(const Points& a, const Points& b) {
  double sum = 0;
  for (size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]).dot(a[k] - b[k]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

void WriteRig(const fs::path& folder, const std::vector<View>& photos) {
  fs::create_directories(folder);
  std::ofstream yaml(folder / "rig.yaml");
  yaml << "version: 1\nscheme: custom\npoints_origin: 0\ntriangles: auto\n"
       << "expressions: [neutral" << (photos.size() > 2 ? ", smile" : "") << "]\nimages:\n";
  for (size_t i = 0; i < photos.size(); ++i) {
    const std::string name = "view" + std::to_string(i);
    REQUIRE(cv::imwrite((folder / (name + ".png")).string(), photos[i].image));
    WritePts((folder / (name + ".pts")).string(), photos[i].points, 0);
    yaml << "  - {file: " << name << ".png, expression: " << photos[i].expression << "}\n";
  }
  // With expressions, the points they do not move (the nose, the eye corners) are the rigid
  // ones, as a custom scheme must say.
  if (photos.size() > 2)
    yaml << "rigid_points: [27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45]\n";
}

// The rig's two photos, at yaw -30 and +30, and the third views asked for.
std::vector<View> RigPhotos(const FaceGenerator& subject) {
  return {Generate(subject, {-30, 0, 0}, 2.0, {320, 240}),
          Generate(subject, {30, 0, 0}, 2.0, {320, 240})};
}
const std::vector<HeadAngles> kThirdViews = {{0, 0, 0}, {12, -6, 4}, {-18, 8, -3}, {20, 5, 0}};

std::string FrameName(int t) {
  char name[32];
  std::snprintf(name, sizeof name, "f%03d.png", t);
  return name;
}

}  // namespace

TEST_CASE("Fig. 5: two photos and nine marked points give a third view, better than a warp",
          "[synthesize][two_views]") {
  const FaceGenerator subject(3);
  const std::vector<View> photos = RigPhotos(subject);
  TempDir dir;
  WriteRig(dir.path() / "rig", photos);
  const Rig rig = LoadRig((dir.path() / "rig").string());
  const RigModel model = PrepareRig(rig);
  REQUIRE(model.orientation_source == OrientationSource::kTwoViews);
  const FaceSynthesizer synthesizer(rig, model, {});

  std::printf("%-22s %9s %9s %9s %8s %8s %8s %8s\n", "third view", "pts ours", "pts all", "pts TPS",
              "dB ours", "dB TPS", "SSIM our", "SSIM TPS");
  for (const HeadAngles& pose : kThirdViews) {
    const View third = Generate(subject, pose, 2.3, {330, 250});
    INFO("third view at yaw " << pose.yaw_deg << ", pitch " << pose.pitch_deg);
    const Points marked = PaperMarked(third.points);

    // Ours: the rig's bases fitted to the marked points, the face drawn from both photos.
    const Points ours = synthesizer.PointsFor(marked, {1.0});
    const Points from_all = synthesizer.PointsFor(third.points, {1.0});
    const SynthesizedFace face =
        synthesizer.Render(UniformShape(ours, {1.0}), kSize, OrientHead(rig, model, ours, {1.0}));
    REQUIRE(NothingDrawn(face).empty());
    cv::Mat drawn(kSize, CV_8UC3, cv::Scalar::all(128));
    face.bgr.copyTo(drawn(face.roi), face.mask);

    // The peer: the nearer photo warped through the same points.
    const View& nearer = std::abs(pose.yaw_deg - photos[0].pose.yaw_deg) <
                                 std::abs(pose.yaw_deg - photos[1].pose.yaw_deg)
                             ? photos[0]
                             : photos[1];
    const ThinPlateSpline forward(nearer.points, marked);
    Points peer;
    for (const auto& p : nearer.points) peer.push_back(forward(p));
    const cv::Mat warped = WarpThinPlate(nearer.image, nearer.points, marked, kSize);

    const cv::Mat region = FaceRegion(third.points, kSize);
    const double ours_rms = Rms(ours, third.points), all_rms = Rms(from_all, third.points),
                 peer_rms = Rms(peer, third.points);
    const double ours_db = Psnr(drawn, third.image, region),
                 peer_db = Psnr(warped, third.image, region);
    const double ours_ssim = Ssim(drawn, third.image, region),
                 peer_ssim = Ssim(warped, third.image, region);
    std::printf("yaw %+4.0f pitch %+3.0f     %9.2f %9.2f %9.2f %8.2f %8.2f %8.3f %8.3f\n",
                pose.yaw_deg, pose.pitch_deg, ours_rms, all_rms, peer_rms, ours_db, peer_db,
                ours_ssim, peer_ssim);
    if (const char* keep = std::getenv("RETARGET_TEST_PICTURES")) {
      cv::Mat row;
      cv::hconcat(std::vector<cv::Mat>{third.image, drawn, warped}, row);
      cv::imwrite(std::string(keep) + "/two_views_yaw" + std::to_string(int(pose.yaw_deg)) + ".png",
                  row);
    }
    CHECK(ours_rms < kPointRatio * peer_rms);
    CHECK(ours_rms < kFewPointRatio * all_rms + 0.1);  // + 0.1 px: both near exact
    CHECK(ours_db > peer_db + kPsnrGainDb);
    CHECK(ours_ssim > peer_ssim + kSsimGain);
  }
}

TEST_CASE("Fig. 5 through the video job: nine imported points per frame fit like all of them",
          "[synthesize][two_views][cli]") {
  const FaceGenerator subject(3);
  // Neutral alone, or neutral and smile (each at both poses): the nine points fix the
  // expression too, the third views smiling by half.
  const bool smiling = GENERATE(false, true);
  INFO((smiling ? "neutral and smile" : "neutral"));
  TempDir dir;
  std::vector<View> photos = RigPhotos(subject);
  const FaceGenerator::Weights half_smile = {{"smile", 0.5}, {"neutral", 0.5}};
  if (smiling)
    for (const double yaw : {-30.0, 30.0})
      photos.push_back(Generate(subject, {yaw, 0, 0}, 2.0, {320, 240}, {{"smile", 1.0}}));
  WriteRig(dir.path() / "rig", photos);
  // Each third view held for a few frames (the job smooths pose and expression over time);
  // the track gives the nine marked points of each frame, or all of them.
  constexpr int kHold = 8;
  std::vector<View> frames;
  std::ofstream few(dir / "few.jsonl"), all(dir / "all.jsonl");
  for (const HeadAngles& pose : kThirdViews) {
    const View view = Generate(subject, pose, 2.3, {330, 250},
                               smiling ? half_smile : FaceGenerator::Weights{{"neutral", 1.0}});
    for (int i = 0; i < kHold; ++i) {
      const int t = static_cast<int>(frames.size());
      REQUIRE(cv::imwrite(dir / FrameName(t), view.image));
      few << FormatTrackLine({t, PaperMarked(view.points), 1.0, std::nullopt}) << "\n";
      all << FormatTrackLine({t, view.points, 1.0, std::nullopt}) << "\n";
      frames.push_back(view);
    }
  }
  few.close(), all.close();
  Ffmpeg({"-framerate", "30", "-i", dir / "f%03d.png", "-c:v", "libx264", "-crf", "10", "-pix_fmt",
          "yuv420p", dir / "third.mp4"});
  const auto rms_of = [&](const std::string& track) {
    const std::string report = dir / (track + ".report.jsonl");
    const CommandResult r =
        RunRetarget({"-q", "--input", dir / "third.mp4", "--rig", dir / "rig", "--track-file",
                     dir / (track + ".jsonl"), "--report", report, "-o", dir / (track + ".mp4")});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto lines = ReadLines(report);
    REQUIRE(lines.size() == frames.size());
    std::vector<double> per_view;
    for (size_t v = 0; v < kThirdViews.size(); ++v) {  // each hold's last frame: settled
      const size_t t = (v + 1) * kHold - 1;
      INFO(lines[t]);
      REQUIRE(lines[t].find("\"status\": \"ok\"") != std::string::npos);
      per_view.push_back(Rms(ParseTrackLine(lines[t], "report").points, frames[t].points));
    }
    return per_view;
  };
  const std::vector<double> from_few = rms_of("few"), from_all = rms_of("all");
  std::printf("%-22s %9s %9s  (%s)\n", "job, third view", "9 points", "all",
              smiling ? "rig neutral+smile, views half smiling" : "rig neutral");
  for (size_t v = 0; v < kThirdViews.size(); ++v) {
    std::printf("yaw %+4.0f pitch %+3.0f     %9.2f %9.2f\n", kThirdViews[v].yaw_deg,
                kThirdViews[v].pitch_deg, from_few[v], from_all[v]);
    CHECK(from_few[v] < kFewPointRatio * from_all[v] + 0.1);
  }
}

}  // namespace retarget
