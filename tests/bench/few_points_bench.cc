// Few points against a spline on real faces: the paper's Fig. 5 protocol as self-reenactment
// through the video job. From each real clip (../shared/data/video), five of the performer's
// own frames become a rig (neutral front, turned each way, a smile, an open mouth), and 21
// other frames, each held for a few frames, drive it through `--track-file`: every tracked
// point known, or only the nine the paper marks (eye corners, nose base, mouth corners, jaw
// ends; the rest -1 -1). The peer: the rig photo nearest in yaw warped by a thin-plate spline
// through the same nine points. Measured inside the driving frame's own face (the hull of its
// tracked points, a few pixels in): PSNR and SSIM of the output against the frame itself.
//   few_points_bench [WORD...]       only the clips whose name contains every WORD
//   RETARGET_BENCH_ARGS="..."         more arguments for every retarget run
//   RETARGET_BENCH_KEEP=DIR           keeps each clip's rig, driving clip and outputs in DIR
// Targets (issue 38): nine points at least 1 dB and 0.03 SSIM above the spline.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "face/face_layout.h"
#include "stages/rig/pts_io.h"
#include "stages/track/track_io.h"
#include "tests/testing/bench_cases.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {
namespace {

std::vector<std::string> g_words;

constexpr int kDriving = 21;  // driving frames per clip
constexpr int kHold = 8;      // each held this many frames: the job smooths over time
constexpr int kApart = 10;    // driving frames at least this far from the rig's
constexpr int kErodePx = 9;   // the measured face, this far inside its points' hull

// A frame's face as the rig chooses among them: roll taken out, in eye distances.
struct Reading {
  double yaw = 0;      // the nose base's offset from the eyes' midpoint, along the eye line
  double opening = 0;  // inner lips apart
  double width = 0;    // mouth corners apart
};

Reading Read(const Points& p) {
  static const FaceLayout layout = Ibug68Layout();
  const cv::Point2d left = Centroid(p, layout.eyes[0]), right = Centroid(p, layout.eyes[1]);
  const cv::Point2d axis = right - left, mid = 0.5 * (left + right);
  const double iod = cv::norm(axis), cs = axis.x / iod, sn = axis.y / iod;
  auto local = [&](int k) {
    const cv::Point2d d = p[k] - mid;
    return cv::Point2d((cs * d.x + sn * d.y) / iod, (-sn * d.x + cs * d.y) / iod);
  };
  return {local(33).x, local(66).y - local(62).y, cv::norm(local(54) - local(48))};
}

struct RigFrame {
  int64_t frame;
  std::string file, expression;
};

// The rig's five frames: neutral front, turned most each way, widest smile, widest open.
std::vector<RigFrame> ChooseRig(const std::map<int64_t, Reading>& readings) {
  std::vector<double> openings, widths;
  for (const auto& [f, r] : readings) openings.push_back(r.opening), widths.push_back(r.width);
  const double calm = Median(openings), width = Median(widths);
  std::vector<RigFrame> chosen;
  const auto far_from_chosen = [&](int64_t f) {
    for (const auto& c : chosen)
      if (std::abs(c.frame - f) < kApart) return false;
    return true;
  };
  const auto best = [&](const std::string& file, const std::string& expression, auto score) {
    int64_t at = -1;
    double top = -1e18;
    for (const auto& [f, r] : readings)
      if (far_from_chosen(f) && score(r) > top) top = score(r), at = f;
    if (at >= 0) chosen.push_back({at, file, expression});
  };
  best("neutral_front.png", "neutral", [&](const Reading& r) {
    return -(std::abs(r.yaw) + std::abs(r.opening - calm) + std::abs(r.width - width));
  });
  best("neutral_left.png", "neutral",
       [&](const Reading& r) { return r.opening <= calm ? -r.yaw : -1e9; });
  best("neutral_right.png", "neutral",
       [&](const Reading& r) { return r.opening <= calm ? r.yaw : -1e9; });
  best("smile.png", "smile",
       [&](const Reading& r) { return r.opening <= calm ? r.width - std::abs(r.yaw) : -1e9; });
  best("open.png", "open", [&](const Reading& r) { return r.opening - std::abs(r.yaw); });
  return chosen;
}

std::vector<int64_t> ChooseDriving(const std::map<int64_t, Reading>& readings,
                                   const std::vector<RigFrame>& rig) {
  std::vector<int64_t> candidates;
  for (const auto& [f, r] : readings) {
    bool apart = true;
    for (const auto& c : rig) apart = apart && std::abs(c.frame - f) >= kApart;
    if (apart) candidates.push_back(f);
  }
  std::vector<int64_t> out;
  for (int i = 0; i < kDriving && !candidates.empty(); ++i)
    out.push_back(candidates[(candidates.size() - 1) * i / (kDriving - 1)]);
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

struct Score {
  std::vector<double> db, ssim;
  void Add(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
    db.push_back(Psnr(a, b, mask));
    ssim.push_back(Ssim(a, b, mask));
  }
};

void RunClip(const BenchClip& clip) {
  TempDir dir;
  const Track track = TrackVideo(clip.video, dir, clip.name);
  const std::vector<cv::Mat> frames = DecodeWithFfmpeg(clip.video);
  std::map<int64_t, Reading> readings;
  // Frames whose face is whole in the picture (a rig photo's points must be in it).
  const auto inside = [&](const Points& p) {
    const cv::Rect2d picture(1, 1, frames.front().cols - 2, frames.front().rows - 2);
    return std::all_of(p.begin(), p.end(),
                       [&](const cv::Point2d& q) { return picture.contains(q); });
  };
  for (const auto& [f, p] : track)
    if (f < static_cast<int64_t>(frames.size()) && inside(p)) readings[f] = Read(p);
  const std::vector<RigFrame> rig = ChooseRig(readings);
  if (rig.size() < 5) {
    fmt::print("{:<5} too few distinct frames for a rig\n", clip.name);
    return;
  }
  const fs::path rig_dir = dir.path() / "rig";
  fs::create_directories(rig_dir);
  std::ofstream yaml(rig_dir / "rig.yaml");
  yaml << "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\n"
       << "expressions: [neutral, smile, open]\nimages:\n";
  for (const auto& r : rig) {
    REQUIRE(cv::imwrite((rig_dir / r.file).string(), frames[r.frame]));
    WritePts((rig_dir / fs::path(r.file).replace_extension(".pts")).string(), track.at(r.frame), 0);
    yaml << "  - {file: " << r.file << ", expression: " << r.expression << "}\n";
  }
  yaml.close();

  const std::vector<int64_t> driving = ChooseDriving(readings, rig);
  std::ofstream few(dir / "few.jsonl"), all(dir / "all.jsonl");
  int t = 0;
  for (int64_t f : driving)
    for (int i = 0; i < kHold; ++i, ++t) {
      char name[32];
      std::snprintf(name, sizeof name, "d%04d.png", t);
      REQUIRE(cv::imwrite(dir / name, frames[f]));
      few << FormatTrackLine({t, PaperMarked(track.at(f)), 1.0}) << "\n";
      all << FormatTrackLine({t, track.at(f), 1.0}) << "\n";
    }
  few.close(), all.close();
  Ffmpeg({"-framerate", "30", "-i", dir / "d%04d.png", "-c:v", "ffv1", dir / "drive.mkv"});

  // The peer: the rig photo nearest in yaw (as the nine points read it) warped through them.
  std::map<std::string, Score> scores;
  for (const std::string mode : {"absolute", "relative"})
    for (const std::string points : {"few", "all"}) {
      const std::string out = dir / (mode + "-" + points + ".mkv");
      const std::string report = dir / (mode + "-" + points + ".report.jsonl");
      RetargetLossless(dir / "drive.mkv", rig_dir, out,
                       {"--track-file", dir / (points + ".jsonl"), "--set", "fit.mode=" + mode,
                        "--report", report});
      // A frame not drawn (held or shown unchanged) would score as the frame itself.
      int undrawn = 0;
      for (const std::string& line : ReadLines(report))
        undrawn += line.find("\"status\": \"ok\"") == std::string::npos;
      if (undrawn)
        fmt::print("{:<5} {} {}: {} frames not drawn\n", clip.name, mode, points, undrawn);
      const std::vector<cv::Mat> drawn = DecodeWithFfmpeg(out);
      REQUIRE(drawn.size() == driving.size() * kHold);
      for (size_t d = 0; d < driving.size(); ++d) {
        const cv::Mat& truth = frames[driving[d]];
        scores[mode + " " + points].Add(drawn[(d + 1) * kHold - 1], truth,
                                        FaceRegion(track.at(driving[d]), truth.size()));
      }
    }
  for (int64_t f : driving) {
    const Points marked = PaperMarked(track.at(f));
    const double yaw = Read(track.at(f)).yaw;
    const RigFrame* nearest = &rig.front();
    for (const auto& r : rig)
      if (std::abs(readings.at(r.frame).yaw - yaw) <
          std::abs(readings.at(nearest->frame).yaw - yaw))
        nearest = &r;
    const cv::Mat& photo = frames[nearest->frame];
    const cv::Mat warped =
        WarpThinPlate(photo, PaperMarked(track.at(nearest->frame)), marked, photo.size());
    scores["tps few"].Add(warped, frames[f], FaceRegion(track.at(f), photo.size()));
    if (std::getenv("RETARGET_BENCH_KEEP"))
      cv::imwrite(dir / fmt::format("tps{:02d}.png", scores["tps few"].db.size() - 1), warped);
  }
  const auto row = [&](const std::string& key) {
    const Score& s = scores[key];
    return fmt::format("{:6.2f} {:6.3f}", Mean(s.db), Mean(s.ssim));
  };
  fmt::print("{:<5} {:>3}  {}   {}   {}   {}   {}\n", clip.name, driving.size(),
             row("absolute few"), row("absolute all"), row("relative few"), row("relative all"),
             row("tps few"));
  if (const char* keep = std::getenv("RETARGET_BENCH_KEEP"))  // the rig, clips and outputs
    fs::copy(dir.path(), fs::path(keep) / clip.name,
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const Score& ours = scores["absolute few"];
  const Score& peer = scores["tps few"];
  fmt::print("{:<5}      absolute, nine points over the spline: {:+.2f} dB, {:+.3f} SSIM{}\n", "",
             Mean(ours.db) - Mean(peer.db), Mean(ours.ssim) - Mean(peer.ssim),
             Mean(ours.db) - Mean(peer.db) >= 1.0 && Mean(ours.ssim) - Mean(peer.ssim) >= 0.03
                 ? "  (target met)"
                 : "");
}

TEST_CASE("few_points_bench") {
  if (!HaveResearchVideos()) {
    fmt::print("few_points_bench: skipped, the real clips are absent ({})\n", ResearchVideosDir());
    return;
  }
  fmt::print("rig: five of the clip's frames; {} others, each held {} frames, drive it\n", kDriving,
             kHold);
  fmt::print("{:<5} {:>3}  {:>13}   {:>13}   {:>13}   {:>13}   {:>13}\n", "clip", "n",
             "abs 9 dB/SSIM", "abs all", "rel 9", "rel all", "TPS 9");
  for (const BenchClip& clip : RealClips())
    if (Matches(clip.name, g_words)) RunClip(clip);
}

}  // namespace
}  // namespace retarget::testing

int main(int argc, char** argv) {
  retarget::testing::g_words.assign(argv + 1, argv + argc);
  return retarget::testing::RunTestCases(argv[0]);
}
