// Segments, plans, joins and batches through the real binary and the shipped engine scripts
// (docs/segments.md): a plan's segments run through GNU parallel and joined are the single
// run, frame for frame, with its timestamps and audio.
#include <signal.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"

namespace retarget::testing {
namespace {

const std::string kExample = SourceDir() + "/examples/reference.mp4";
const std::string kRig = SourceDir() + "/examples/subject";

// ffmpeg's per-packet checksums of a file's streams of `type` ("v" or "a"), copied as they
// are: the lines without the header.
std::vector<std::string> PacketSums(const std::string& path, const std::string& type) {
  const CommandResult r = RunCommand({"ffmpeg", "-v", "error", "-i", path, "-map", "0:" + type,
                                      "-c", "copy", "-f", "framemd5", "-"});
  REQUIRE(r.exit_code == 0);
  std::vector<std::string> lines;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  return lines;
}

void RequireOk(const CommandResult& r) {
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
}

// Every frame of `b` against `a`: how many are identical, and the lowest PSNR of the others.
struct FrameComparison {
  size_t frames = 0, identical = 0;
  double worst_psnr = 1e9;
};
FrameComparison CompareFrames(const std::string& a, const std::string& b) {
  const auto fa = DecodeWithFfmpeg(a), fb = DecodeWithFfmpeg(b);
  REQUIRE(fa.size() == fb.size());
  FrameComparison c;
  c.frames = fa.size();
  for (size_t i = 0; i < fa.size(); ++i) {
    if (cv::norm(fa[i], fb[i], cv::NORM_INF) == 0) {
      ++c.identical;
    } else {
      c.worst_psnr = std::min(c.worst_psnr, Psnr(fa[i], fb[i]));
    }
  }
  return c;
}

// The joined video is the single run's: frame count and timestamps exactly, the audio's
// packets identical, every frame identical (or, where the state could not be the same,
// within kMinPsnrDb).
constexpr double kMinPsnrDb = 50;
void RequireSameVideo(const std::string& single, const std::string& joined) {
  const VideoProbe s = Probe(single), j = Probe(joined);
  CHECK(j.frame_times == s.frame_times);
  CHECK(j.audio_streams == s.audio_streams);
  CHECK(PacketSums(joined, "a") == PacketSums(single, "a"));
  const FrameComparison c = CompareFrames(single, joined);
  INFO(c.identical << " of " << c.frames << " frames identical, the others >= " << c.worst_psnr
                   << " dB");
  CHECK(c.identical == c.frames);
  CHECK(c.worst_psnr >= kMinPsnrDb);
}

std::string Env(const std::string& name, const std::string& value) { return name + "=" + value; }

}  // namespace

TEST_CASE("A plan's segments run through GNU parallel join into the single run, frame for frame",
          "[cli][segments][heavy]") {
  if (RunCommand({"parallel", "--version"}).exit_code != 0) {
    WARN("SKIPPED: GNU parallel is not installed (scripts/test installs it)");
    return;
  }
  TempDir dir;
  // The example with a key frame every 10 frames, so that segments start decoding at one.
  const std::string input = dir / "keyed.mp4";
  Ffmpeg(
      {"-i", kExample, "-c:v", "libx264", "-g", "10", "-sc_threshold", "0", "-c:a", "copy", input});
  const std::string single = dir / "single.mkv", joined = dir / "joined.mkv";
  RequireOk(RunRetarget(
      {"-q", "--input", input, "--rig", kRig, "-o", single, "--set", "encode.codec=ffv1"}));
  // The shipped script: plan, 4 segments as 2 parallel jobs, join.
  RequireOk(
      RunCommand({"env", Env("RETARGET", RetargetBinary()), SourceDir() + "/engines/parallel.sh",
                  "--input", input, "--rig", kRig, "-o", joined, "--segments", "4", "--jobs", "2",
                  "--work", dir / "work", "--", "--set", "encode.codec=ffv1"}));
  RequireSameVideo(single, joined);
  CHECK(Probe(joined).frame_times.size() == Probe(input).frame_times.size());

  const std::string plan = dir / "work/plan.json";
  const std::string part2 = dir / "work/plan.part002.nut";
  const auto before_seek = PacketSums(dir / "work/plan.part003.nut", "v");
  {  // a finished segment run again is skipped
    INFO("a finished segment run again is skipped");
    const CommandResult again = RunRetarget({"--plan", plan, "--segment", "2"});
    RequireOk(again);
    CHECK(again.err.find("done already") != std::string::npos);
  }
  {  // the last segment starts decoding at the key frame before its warm-up
    INFO("the last segment seeks");
    fs::remove(dir / "work/plan.part003.nut");
    const CommandResult seeking = RunRetarget({"-v", "--plan", plan, "--segment", "3"});
    RequireOk(seeking);
    CHECK(seeking.err.find("starting at key frame 30") != std::string::npos);  // 90 - 60
    CHECK(seeking.err.find("landed elsewhere") == std::string::npos);
    CHECK(PacketSums(dir / "work/plan.part003.nut", "v") == before_seek);
  }
  {  // a killed segment, rerun (by the Slurm script), gives the same result
    INFO("a killed segment, rerun (by the Slurm script), gives the same result");
    const auto before = PacketSums(joined, "v");
    fs::remove(part2);
    const pid_t pid = SpawnWhenWriting({RetargetBinary(), "-q", "--plan", plan, "--segment", "2"},
                                       fs::path(dir / "work"));
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    CHECK(!fs::exists(part2));
    const CommandResult refused = RunRetarget({"join", plan, "-o", dir / "again.mkv"});
    CHECK(refused.exit_code == 1);
    RequireOk(RunCommand({"env", Env("RETARGET", RetargetBinary()), Env("SLURM_ARRAY_TASK_ID", "2"),
                          "bash", SourceDir() + "/engines/slurm/segments.sbatch", plan}));
    RequireOk(RunRetarget({"-q", "join", plan, "-o", dir / "again.mkv"}));
    CHECK(PacketSums(dir / "again.mkv", "v") == before);
    CHECK(PacketSums(dir / "again.mkv", "a") == PacketSums(joined, "a"));
  }
  {  // H.264 segments join into the input's frame count and timestamps exactly
    INFO("H.264 segments join into the input's frame count and timestamps exactly");
    // (GOPs closed at every seam, B-frames reordered across none.)
    const std::string h264 = dir / "h264";
    fs::create_directories(h264);
    RequireOk(RunRetarget({"-q", "plan", "--input", kExample, "--rig", kRig, "--segments", "3",
                           "-o", h264 + "/p.json"}));
    RequireOk(RunCommand({"parallel", "-j2", RetargetBinary(), "-q", "--plan", h264 + "/p.json",
                          "--segment", "{}", ":::", "0", "1", "2"}));
    RequireOk(RunRetarget({"-q", "join", h264 + "/p.json", "-o", h264 + "/joined.mp4"}));
    const VideoProbe in = Probe(kExample), out = Probe(h264 + "/joined.mp4");
    CHECK(out.codec == "h264");
    CHECK(out.frame_times == in.frame_times);
    CHECK(PacketSums(h264 + "/joined.mp4", "a") == PacketSums(kExample, "a"));  // copied once
  }
  {  // joining with a missing segment is refused, naming it
    INFO("joining with a missing segment is refused, naming it");
    fs::remove(dir / "work/plan.part001.nut");
    const CommandResult r = RunRetarget({"join", plan, "-o", dir / "refused.mkv"});
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("segment 1") != std::string::npos);
    CHECK(r.err.find("is missing") != std::string::npos);
    CHECK(!fs::exists(dir / "refused.mkv"));
  }
}

namespace {

// The example's first `seconds` (30 frames a second, with sound), for the quicker cases: they
// run the sanitized binary too, where every frame costs.
std::string ShortClip(const TempDir& dir, const std::string& seconds) {
  const std::string clip = dir / "short.mp4";
  Ffmpeg({"-i", kExample, "-t", seconds, "-c:v", "libx264", "-preset", "ultrafast", "-c:a", "aac",
          clip});
  return clip;
}

}  // namespace

TEST_CASE("A range writes only its frames, video only, numbered and timed as the report does",
          "[cli][segments]") {
  TempDir dir;
  const std::string clip = ShortClip(dir, "2");
  RequireOk(RunRetarget({"-q", "--input", clip, "--rig", kRig, "-o", dir / "single.mkv", "--set",
                         "encode.codec=ffv1"}));
  // Frames 45-59 after a warm-up of 40 (5-44), not from the clip's start: the stages' state at
  // frame 45 must be the single run's (the tone's smoothing, slowest to forget, takes ~30
  // frames to fall below a pixel step; a 10-frame warm-up differs for 19 frames).
  RequireOk(RunRetarget({"-q", "--input", clip, "--rig", kRig, "--range", "1.5s:2s", "--warm-up",
                         "40", "-o", dir / "part.nut", "--report", dir / "part.jsonl", "--set",
                         "encode.codec=ffv1"}));
  const auto lines = ReadLines(dir / "part.jsonl");
  REQUIRE(lines.size() == 15);  // 0.5 s at 30 fps
  CHECK(lines.front().find("\"frame\": 45,") != std::string::npos);
  CHECK(lines.back().find("\"frame\": 59,") != std::string::npos);
  const VideoProbe part = Probe(dir / "part.nut");
  CHECK(part.audio_streams == 0);
  REQUIRE(part.frame_times.size() == 15);
  CHECK(part.frame_times.front() == Approx(1.5));
  const auto all = DecodeWithFfmpeg(dir / "single.mkv"), some = DecodeWithFfmpeg(dir / "part.nut");
  REQUIRE(all.size() == 60);
  REQUIRE(some.size() == 15);
  for (size_t i = 0; i < some.size(); ++i) CHECK(cv::norm(all[45 + i], some[i], cv::NORM_INF) == 0);
}

TEST_CASE("Join refuses segments from another plan, made by hand, or from a changed input",
          "[cli][segments]") {
  TempDir dir;
  const std::string clip = ShortClip(dir, "0.5");  // 15 frames: segments 0:8 and 8:15
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  // Plan a with both segments run; plan b (another warm-up, so another plan) with its first.
  const auto plan = [&](const std::string& path, const std::string& warm_up, int segments_run) {
    RequireOk(RunRetarget({"-q", "plan", "--input", clip, "--rig", kRig, "--segments", "2",
                           "--warm-up", warm_up, "-o", path}));
    for (int k = 0; k < segments_run; ++k)
      RequireOk(RunRetarget({"-q", "--plan", path, "--segment", std::to_string(k)}));
  };
  plan(dir / "a/plan.json", "60", 2);
  plan(dir / "b/plan.json", "30", 1);
  RequireOk(RunRetarget({"-q", "join", dir / "a/plan.json", "-o", dir / "a.mp4"}));
  const auto refused = [&](const std::string& why) {
    const CommandResult r = RunRetarget({"join", dir / "a/plan.json", "-o", dir / "no.mp4"});
    INFO(r.err);
    CHECK(r.exit_code == 1);
    CHECK(r.err.find(why) != std::string::npos);
    CHECK(!fs::exists(dir / "no.mp4"));
  };
  fs::copy_file(dir / "b/plan.part000.mp4", dir / "a/plan.part000.mp4",
                fs::copy_options::overwrite_existing);
  refused("segment 0 (" + (dir / "a/plan.part000.mp4") + ") was made from another plan");
  RequireOk(RunRetarget({"-q", "--input", clip, "--rig", kRig, "--range", "0:8", "-o",
                         dir / "a/plan.part000.mp4", "--overwrite"}));
  refused("was not made by a plan's segment run");
  // A rerun of the segment replaces what is not its own.
  RequireOk(RunRetarget({"-q", "--plan", dir / "a/plan.json", "--segment", "0"}));
  RequireOk(RunRetarget({"-q", "join", dir / "a/plan.json", "-o", dir / "again.mp4"}));
  CHECK(PacketSums(dir / "again.mp4", "v") == PacketSums(dir / "a.mp4", "v"));

  std::ofstream(dir / "a/plan.json", std::ios::app) << " ";  // still the same JSON
  RequireOk(RunRetarget({"-q", "join", dir / "a/plan.json", "-o", dir / "spaced.mp4"}));
  {
    std::ifstream in(dir / "a/plan.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("\"warm_up_frames\": 60"), 20, "\"warm_up_frames\": 61");
    std::ofstream(dir / "a/plan.json") << text;
  }
  const CommandResult edited = RunRetarget({"--plan", dir / "a/plan.json", "--segment", "0"});
  CHECK(edited.exit_code == 2);
  CHECK(edited.err.find("edited since it was made") != std::string::npos);

  std::ofstream(clip, std::ios::app) << "changed";
  const CommandResult changed = RunRetarget({"--plan", dir / "b/plan.json", "--segment", "1"});
  CHECK(changed.exit_code == 1);
  CHECK(changed.err.find("changed since the plan was made") != std::string::npos);
}

TEST_CASE("A batch runs every row, skips complete outputs, redoes unfinished ones, and reports",
          "[cli][segments][batch]") {
  TempDir dir;
  const std::string clip = ShortClip(dir, "0.5");
  fs::copy_file(clip, dir / "second.mp4");
  std::ofstream(dir / "jobs.csv") << "input,rig,output\n"
                                  << "short.mp4," << kRig << ",out/first.mp4\n"
                                  << "# a comment\n"
                                  << "second.mp4," << kRig << ",\n"
                                  << "missing.mp4," << kRig << ",out/third.mp4\n";
  fs::create_directories(dir / "out");
  const CommandResult first = RunRetarget({"batch", dir / "jobs.csv"});
  CHECK(first.exit_code == 1);  // the missing input's row failed, the others ran
  CHECK(first.err.find("row 0: done, 15 frames") != std::string::npos);
  CHECK(first.err.find("row 1: done, 15 frames") != std::string::npos);
  CHECK(first.err.find("row 2: failed: " + (dir / "missing.mp4") + ": no such file") !=
        std::string::npos);
  CHECK(first.out.find("row  status") != std::string::npos);  // the final table
  CHECK(fs::exists(dir / "out/first.mp4"));
  CHECK(fs::exists(dir / "second.retargeted.mp4"));

  const CommandResult again = RunRetarget({"batch", dir / "jobs.csv"});
  CHECK(again.err.find("row 0: skipped") != std::string::npos);
  CHECK(again.err.find("row 1: skipped") != std::string::npos);

  // A run killed before its rename leaves no output: the row is redone; a file the batch
  // did not make is left alone unless --overwrite.
  fs::remove(dir / "second.retargeted.mp4");
  const CommandResult row1 = RunRetarget({"batch", dir / "jobs.csv", "--row", "1"});
  CHECK(row1.exit_code == 0);
  CHECK(row1.err.find("row 1: done") != std::string::npos);
  CHECK(row1.err.find("row 0") == std::string::npos);
  std::ofstream(dir / "out/first.mp4") << "someone else's";
  const CommandResult foreign = RunRetarget({"batch", dir / "jobs.csv", "--row", "0"});
  CHECK(foreign.exit_code == 1);
  CHECK(foreign.err.find("was not made by this batch") != std::string::npos);
  CHECK(RunRetarget({"-q", "batch", dir / "jobs.csv", "--row", "0", "--overwrite"}).exit_code == 0);
  const CommandResult status = RunRetarget({"batch", dir / "jobs.csv", "--status"});
  CHECK(status.err.find("row 0: done") != std::string::npos);
  CHECK(status.err.find("row 1: done") != std::string::npos);
  CHECK(status.exit_code == 1);  // row 2 is not

  std::ofstream(dir / "jobs.yaml")
      << "jobs:\n  - {input: short.mp4, rig: " << kRig << ", output: out/first.mp4}\n";
  const CommandResult yaml = RunRetarget({"batch", dir / "jobs.yaml", "--status"});
  CHECK(yaml.exit_code == 0);
  CHECK(yaml.err.find("row 0: done") != std::string::npos);
  std::ofstream(dir / "bad.csv") << "input,rig,output\nonly-one-field\n";
  const CommandResult bad = RunRetarget({"batch", dir / "bad.csv"});
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("bad.csv: line 2: expected input,rig[,output]") != std::string::npos);
}

}  // namespace retarget::testing
