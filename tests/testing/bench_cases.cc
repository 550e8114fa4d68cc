#include "tests/testing/bench_cases.h"

#include "face/face_layout.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include "face/iris.h"
#include "stages/fit/gaze_follower.h"
#include "stages/track/track_io.h"
#include "tests/testing/expression_photo.h"
#include "tests/testing/ground_truth.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {
namespace fs = std::filesystem;

Track TrackVideo(const std::string& video, const TempDir& dir, const std::string& name) {
  const std::string out = dir / (name + ".track.jsonl");
  const CommandResult r = RunRetarget({"-q", "track", "-i", video, "-o", out, "--overwrite"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  Track track;
  auto reader = OpenTrack(out, 0);
  while (auto face = reader->Next()) track[face->frame] = face->points;
  return track;
}

std::map<int64_t, double> TrackedGaze(const TempDir& dir, const std::string& name) {
  std::map<int64_t, double> gaze;
  auto reader = OpenTrack(dir / (name + ".track.jsonl"), 0);
  static const FaceLayout layout = Ibug68Layout();
  while (auto face = reader->Next()) {
    double confidence = 0;
    const auto g = FaceGaze(face->irises, face->points, layout, &confidence);
    if (g && confidence >= kSureGaze) gaze[face->frame] = g->x;
  }
  return gaze;
}

std::vector<BenchClip> RealClips() {
  std::vector<BenchClip> clips;
  if (HaveResearchVideos())
    for (const char* name : {"d0", "d3", "d10", "d11", "d12", "d18", "d19", "d20"})
      clips.push_back({name, ResearchVideosDir() + "/" + name + ".mp4"});
  return clips;
}

BenchClip GeneratedClip(const TempDir& dir, const std::string& name) {
  ClipSpec spec;
  spec.path_kind = name == "gen-starts-smiling" ? ExpressionPath::kStartsSmiling
                   : name == "gen-talking"      ? ExpressionPath::kTalking
                                                : ExpressionPath::kBlinking;
  spec.size = {480, 360};
  spec.scale = 1.5;
  spec.frames = 150;
  spec.yaw_amplitude = 15;
  const fs::path folder = dir.path() / name;
  WriteGroundTruthClip(folder, spec);
  return {name, (folder / "ref.mp4").string()};
}

namespace {

// A rig without one expression's photos.
void DropExpression(const std::string& folder, const std::string& expression) {
  std::ifstream in(fs::path(folder) / "rig.yaml");
  std::string text, line;
  while (std::getline(in, line)) {
    if (line.find("expression: " + expression) != std::string::npos) continue;
    if (line.rfind("expressions:", 0) == 0) {
      const size_t at = line.find(", " + expression);
      if (at != std::string::npos) line.erase(at, expression.size() + 2);
    }
    text += line + "\n";
  }
  std::ofstream(fs::path(folder) / "rig.yaml") << text;
}

}  // namespace

bool BenchRigAvailable(const std::string& name) {
  return name.rfind("gen-", 0) == 0 || HaveResearchFaces();
}

std::string BenchRig(const TempDir& dir, const std::string& name) {
  const std::string folder = dir / name;
  if (fs::exists(folder)) return folder;
  if (name == "gen-ns" || name == "gen-nso") {
    WriteGeneratedRig(folder, 1, 1.5, RigPhotos::kThreePoses);
    if (name == "gen-ns") DropExpression(folder, "open");
  } else if (name == "photo-ns" || name == "photo-nso") {
    WritePhotoExpressionRig(folder, "image_0010.png",
                            name == "photo-nso"
                                ? std::vector<std::string>{"neutral", "smile", "open"}
                                : std::vector<std::string>{"neutral", "smile"});
  } else if (name == "photo-1") {  // the one portrait most users start from
    WritePhotoExpressionRig(folder, "image_0010.png", {"neutral"}, false);
  } else if (name == "glasses-n") {
    WritePhotoExpressionRig(folder, "breakingbad.jpg", {"neutral"});
  } else {
    FAIL("no bench rig " + name);
  }
  return folder;
}

std::vector<BenchClip> ClipsFor(const TempDir& dir, const std::vector<std::string>& rigs,
                                const std::vector<std::string>& words) {
  auto wanted = [&](const std::string& clip) {
    for (const auto& rig : rigs)
      if (Matches(clip + " " + rig, words) && BenchRigAvailable(rig)) return true;
    return false;
  };
  std::vector<BenchClip> clips;
  for (const auto& clip : RealClips())
    if (wanted(clip.name)) clips.push_back(clip);
  for (const auto& name : kGeneratedClips)
    if (wanted(name)) clips.push_back(GeneratedClip(dir, name));
  return clips;
}

double EyeDistance68(const Points& p) {
  static const FaceLayout layout = Ibug68Layout();
  return EyeDistance(p, layout);
}

bool Matches(const std::string& name, const std::vector<std::string>& words) {
  for (const auto& w : words)
    if (name.find(w) == std::string::npos) return false;
  return true;
}

void RetargetLossless(const std::string& clip, const std::string& rig, const std::string& out,
                      const std::vector<std::string>& more) {
  std::vector<std::string> args{"-q",    "--input",           clip,         "--rig", rig, "-o", out,
                                "--set", "encode.codec=ffv1", "--overwrite"};
  if (const char* extra = std::getenv("RETARGET_BENCH_ARGS")) {
    std::istringstream words(extra);
    for (std::string w; words >> w;) args.push_back(w);
  }
  args.insert(args.end(), more.begin(), more.end());
  const CommandResult r = RunRetarget(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.empty() ? NAN : std::sqrt(s / double(v.size()));
}

}  // namespace retarget::testing
