// What the quality benchmarks share (expression_bench, composite_bench): the clips and rigs
// they run on, running retarget and tracking a video, and the statistics they report.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "face/points.h"
#include "tests/testing/helpers.h"

namespace retarget::testing {

using Track = std::map<int64_t, Points>;  // frame -> 68 tracked points

// The built-in tracker's points of every frame of `video` (`retarget track`, kept in `dir`).
Track TrackVideo(const std::string& video, const TempDir& dir, const std::string& name);
// The gaze along the eyes (FaceGaze's x, the sure readings) of the frames of the track that
// TrackVideo kept under `name`.
std::map<int64_t, double> TrackedGaze(const TempDir& dir, const std::string& name);

struct BenchClip {
  std::string name, video;
};
// The real performers of ../shared/data/video (none when absent).
std::vector<BenchClip> RealClips();
// Generated performers: "gen-starts-smiling", "gen-talking", "gen-blinking" (5 s, 480x360).
BenchClip GeneratedClip(const TempDir& dir, const std::string& name);
inline const std::vector<std::string> kGeneratedClips = {"gen-starts-smiling", "gen-talking",
                                                         "gen-blinking"};

// A rig folder in `dir` by name: "gen-ns" / "gen-nso" (a generated subject: neutral and
// smile, and open; three poses), "photo-ns" / "photo-nso" (../shared/data/faces/
// image_0010.png warped to those expressions, with mirror images), "glasses-n" (the man with
// glasses of breakingbad.jpg and his mirror, neutral only). The photo rigs need the research
// photos.
std::string BenchRig(const TempDir& dir, const std::string& name);
bool BenchRigAvailable(const std::string& name);

// Whether "clip rig" contains every word.
bool Matches(const std::string& name, const std::vector<std::string>& words);

// The clips (real, then generated, made in `dir`) that some available rig of `rigs` runs on
// as a case matching `words`.
std::vector<BenchClip> ClipsFor(const TempDir& dir, const std::vector<std::string>& rigs,
                                const std::vector<std::string>& words);

// How many cases ran, and how many met every target.
struct Verdict {
  int cases = 0, passed = 0;
};

// The eyes' distance of 68 ibug68 points.
double EyeDistance68(const Points& p);

// retarget on `clip` with `rig` into a lossless `out` (.mkv), with the words of
// $RETARGET_BENCH_ARGS added (to compare settings: "--set composite.mode=poisson"), and `more`.
void RetargetLossless(const std::string& clip, const std::string& rig, const std::string& out,
                      const std::vector<std::string>& more = {});

double Median(std::vector<double> v);
double Mean(const std::vector<double>& v);
double Std(const std::vector<double>& v);

}  // namespace retarget::testing
