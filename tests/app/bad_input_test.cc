// The rows of docs/bad-input.md that earlier test files do not already cover,
// each through the real binary with its fixture made at test time: faces that are missing,
// late, several, at the border or tiny (rows 9-14), fit failures from a damaged track
// (13), size changes and absurd sizes (15), faults of the destination and the process
// (16) and broken rigs (17). The README's "Bad input" table maps every row to its tests;
// each case here carries the tag of its row, e.g. [row16].
#include <signal.h>
#include <sys/wait.h>
#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "stages/rig/pts_io.h"
#include "stages/track/track_io.h"
#include "tests/testing/helpers.h"
#include "tests/testing/moving_face.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using namespace testing;

namespace {

MovingFaceOptions Small() { return SmallFaceClip({320, 240}, 100); }

std::string Status(const std::string& report_line) {
  const size_t at = report_line.find("\"status\": \"") + 11;
  return report_line.substr(at, report_line.find('"', at) - at);
}

// A finished run of the main job on `clip`: its result, the report's statuses and the
// output's frame times.
struct JobRun {
  CommandResult result;
  std::vector<std::string> statuses;
  std::vector<std::string> report;
  VideoProbe output;
};

JobRun RunMainJob(const TempDir& dir, const std::string& clip, const fs::path& rig,
                  std::vector<std::string> extra = {}) {
  static int n = 0;
  const std::string out = dir / ("out" + std::to_string(n) + ".mp4");
  const std::string report = dir / ("report" + std::to_string(n++) + ".jsonl");
  std::vector<std::string> args{"--input", clip, "--rig",    rig.string(),
                                "-o",      out,  "--report", report};
  args.insert(args.end(), extra.begin(), extra.end());
  JobRun run;
  run.result = RunRetarget(args);
  if (run.result.exit_code != 0) return run;
  run.report = ReadLines(report);
  for (const auto& line : run.report) run.statuses.push_back(Status(line));
  run.output = Probe(out);
  return run;
}

int Count(const std::vector<std::string>& v, const std::string& s) {
  return int(std::count(v.begin(), v.end(), s));
}

// The mean of a report line's points.
cv::Point2d ReportCentre(const std::string& line) {
  const TrackedFace face = ParseTrackLine(line, "report");
  cv::Point2d sum(0, 0);
  for (const auto& p : face.points) sum += cv::Point2d(p);
  return face.points.empty() ? sum : sum / double(face.points.size());
}

bool OneLine(const std::string& err) { return std::count(err.begin(), err.end(), '\n') == 1; }

}  // namespace

TEST_CASE("No face at all: every frame passed through, with a warning, or a failure if asked",
          "[cli][bad_input][row10]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "empty.mp4";
  WriteMovingFaceClip(clip, Small(), 20, true, 0, 20);
  const JobRun run = RunMainJob(dir, clip, rig);
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  CHECK(run.output.frame_times.size() == 20);
  CHECK(run.output.audio_streams == 1);
  CHECK(Count(run.statuses, "passthrough") == 20);
  CHECK(run.result.err.find("no face was found in any frame") != std::string::npos);
  const CommandResult fail = RunRetarget({"-q", "--input", clip, "--rig", rig.string(), "-o",
                                          dir / "fail.mp4", "--set", "track.on_lost=fail"});
  CHECK(fail.exit_code == 1);
  CHECK(fail.err.find("no face in frame 0 (track.on_lost: fail)") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "fail.mp4"));
}

TEST_CASE("A face from frame 40 only is found there and replaced from then on",
          "[cli][bad_input][row10]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "late.mp4";
  WriteMovingFaceClip(clip, Small(), 60, false, 0, 40);
  const JobRun run = RunMainJob(dir, clip, rig);
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  REQUIRE(run.statuses.size() == 60);
  CHECK(run.output.frame_times.size() == 60);
  for (int t = 0; t < 40; ++t) CHECK(run.statuses[t] == "passthrough");
  // Found on its first frame or soon after, and kept.
  CHECK(Count(std::vector<std::string>(run.statuses.begin() + 40, run.statuses.end()), "ok") >= 18);
  CHECK(run.statuses.back() == "ok");
}

TEST_CASE("A face that leaves for a second is held, then found again", "[cli][bad_input][row9]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "leaves.mp4";
  WriteMovingFaceClip(clip, Small(), 75, false, 20, 50);  // 30 frames = 1 s without a face
  const JobRun run = RunMainJob(dir, clip, rig);
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  REQUIRE(run.statuses.size() == 75);
  CHECK(run.output.frame_times.size() == 75);
  for (int t = 0; t < 20; ++t) CHECK(run.statuses[t] == "ok");
  for (int t = 20; t < 50; ++t) CHECK(run.statuses[t] != "ok");
  for (int t = 55; t < 75; ++t) CHECK(run.statuses[t] == "ok");
  CHECK(run.result.err.find("75 frames (45 ok, 30 held)") != std::string::npos);
}

TEST_CASE("Two faces: the job follows one person and never jumps to the other",
          "[cli][bad_input][row11]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  MovingFaceOptions o;
  o.photo = kTwoFacesPhoto;  // two people; the annotation is the one on the left
  o.size = {480, 270};
  o.face_px = 110;
  const MovingFace face(o);
  const std::string clip = dir / "two.mp4";
  WriteMovingFaceClip(clip, o, 40, false);
  const JobRun run = RunMainJob(dir, clip, rig);
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  REQUIRE(run.report.size() == 40);
  // The picture moves by a similarity, known from the annotated man's true points: the
  // chosen face (either man) is where frame 0's choice moves to, never the other man.
  Points truth0;
  face.Frame(0, &truth0);
  const cv::Point2d chosen0 = ReportCentre(run.report[0]);
  for (int t = 0; t < 40; ++t) {
    INFO("frame " << t);
    REQUIRE(run.statuses[t] == "ok");
    Points truth;
    face.Frame(t, &truth);
    const cv::Mat m = cv::estimateAffinePartial2D(truth0, truth);
    const cv::Point2d moved(
        m.at<double>(0, 0) * chosen0.x + m.at<double>(0, 1) * chosen0.y + m.at<double>(0, 2),
        m.at<double>(1, 0) * chosen0.x + m.at<double>(1, 1) * chosen0.y + m.at<double>(1, 2));
    CHECK(cv::norm(ReportCentre(run.report[t]) - moved) < 0.15 * o.face_px);
  }
  // The same choice on every run.
  const JobRun again = RunMainJob(dir, clip, rig);
  CHECK(again.report.size() == 40);
  for (size_t t = 0; t < again.report.size(); ++t)
    CHECK(cv::norm(ReportCentre(again.report[t]) - ReportCentre(run.report[t])) < 1e-9);
}

TEST_CASE("Faces at the border, tiny or filling the frame: no crash, every frame kept",
          "[cli][bad_input][row14]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  struct Case {
    std::string name;
    double face_px;
    cv::Point2d centre;
  };
  for (const Case& c : {Case{"border", 100, {0.02, 0.5}}, Case{"corner", 100, {0.0, 0.0}},
                        Case{"tiny", 24, {0.5, 0.5}}, Case{"small", 56, {0.5, 0.5}},
                        Case{"filling", 330, {0.5, 0.5}}}) {
    INFO(c.name);
    MovingFaceOptions o = Small();
    o.face_px = c.face_px;
    o.centre = c.centre;
    const std::string clip = dir / (c.name + ".mp4");
    WriteMovingFaceClip(clip, o, 20, false);
    const JobRun run = RunMainJob(dir, clip, rig);
    INFO(run.result.err);
    REQUIRE(run.result.exit_code == 0);
    CHECK(run.statuses.size() == 20);
    CHECK(run.output.frame_times.size() == 20);
    // Found (a 24 px face by the CNN detector, which dlib's misses), but warned of.
    if (c.name == "tiny" || c.name == "small")
      CHECK(run.result.err.find("a face under 64 px wide in 20 frames: too small") !=
            std::string::npos);
  }
}

TEST_CASE("Points no fit can use fall back to the last good frame and never warp garbage",
          "[cli][bad_input][row13]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 20, false);
  REQUIRE(RunRetarget({"-q", "track", "-i", clip, "-o", dir / "good.jsonl"}).exit_code == 0);
  // Damaged frames: 5 collapsed to one point, 6 a million pixels away, 7 with three known
  // points, 8 on a line, 9 mirrored (every triangle reversed).
  std::ofstream bad(dir / "bad.jsonl");
  for (const auto& line : ReadLines(dir / "good.jsonl")) {
    TrackedFace face = ParseTrackLine(line, "good");
    const cv::Point2d c = face.points[30];
    for (size_t i = 0; i < face.points.size(); ++i) {
      auto& p = face.points[i];
      if (face.frame == 5) p = c;
      if (face.frame == 6) p += cv::Point2d(1e6, 1e6);
      if (face.frame == 7 && i >= 3) p = {NAN, NAN};
      if (face.frame == 8) p.y = c.y;
      if (face.frame == 9) p.x = 2 * c.x - p.x;
    }
    bad << FormatTrackLine(face) << "\n";
  }
  bad.close();
  const JobRun run = RunMainJob(dir, clip, rig, {"--track-file", dir / "bad.jsonl"});
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  REQUIRE(run.statuses.size() == 20);
  CHECK(run.output.frame_times.size() == 20);
  for (int t : {5, 6, 7, 8, 9}) {
    INFO("frame " << t << ": " << run.report[t].substr(0, 200));
    CHECK(run.statuses[t] != "ok");
  }
  for (int t : {4, 10, 19}) CHECK(run.statuses[t] == "ok");
  // The held frames show frame 4's face (smoothing may move it a little), in the picture.
  const cv::Point2d good = ReportCentre(run.report[4]);
  CHECK(good.x > 0);
  CHECK(good.x < 320);
  for (int t : {5, 6, 7, 8, 9}) CHECK(cv::norm(ReportCentre(run.report[t]) - good) < 1.0);
  CHECK(run.result.err.find("the track file puts the face outside the picture in 1 frame:") !=
        std::string::npos);
}

// ---- Row 12: fast motion and blur.

TEST_CASE("A jump and motion blur lose the face for a moment at most", "[cli][bad_input][row12]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "fast.mp4";
  // Frames 15-19: a heavy motion blur; from frame 20 the picture jumps 60 px to the right.
  WriteMovingFaceClip(clip, Small(), 40, false, -1, -1, [](int t, cv::Mat& frame) {
    if (t >= 15 && t < 20) cv::blur(frame, frame, {25, 1});
    if (t >= 20) {
      const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 60, 0, 1, 0);
      cv::warpAffine(frame, frame, m, frame.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    }
  });
  const MovingFace face(Small());
  const JobRun run = RunMainJob(dir, clip, rig);
  INFO(run.result.err);
  REQUIRE(run.result.exit_code == 0);
  REQUIRE(run.statuses.size() == 40);
  CHECK(run.output.frame_times.size() == 40);
  // Found again within a few frames of the jump, on the face where it now is.
  for (int t = 25; t < 40; ++t) {
    INFO("frame " << t);
    REQUIRE(run.statuses[t] == "ok");
    Points truth;
    face.Frame(t, &truth);
    cv::Point2d centre(60, 0);
    for (const auto& p : truth) centre += cv::Point2d(p) / double(truth.size());
    CHECK(cv::norm(ReportCentre(run.report[t]) - centre) < 0.15 * Small().face_px);
  }
}

// ---- Rows 1 and 15: inputs FFmpeg cannot decode, sizes that change or are absurd.

TEST_CASE("An unknown video codec fails before any work", "[cli][bad_input][row1]") {
  TempDir dir;
  // An MPEG-4 stream in Matroska whose codec id is renamed to one nobody knows.
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.4", "-c:v", "mpeg4",
          dir / "known.mkv"});
  std::ifstream in(dir / "known.mkv", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const size_t at = bytes.find("V_MPEG4/ISO/ASP");
  REQUIRE(at != std::string::npos);
  bytes.replace(at, 7, "V_QQQQQ");
  std::ofstream(dir / "unknown.mkv", std::ios::binary) << bytes;
  const CommandResult r =
      RunRetarget({"transcode", "-i", dir / "unknown.mkv", "-o", dir / "out.mp4"});
  CHECK(r.exit_code == 1);
  CHECK(r.err == "retarget: error: " + (dir / "unknown.mkv") +
                     ": unsupported video codec (FFmpeg does not know it)\n");
  CHECK_FALSE(fs::exists(dir / "out.mp4"));
}

TEST_CASE("A size change mid-stream keeps every frame at the first size",
          "[cli][bad_input][row15]") {
  TempDir dir;
  // MPEG-TS may change resolution between segments: 160x120, then 200x150 (a row of 600
  // bytes, which once let swscale write past the picture).
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "1", "-c:v", "libx264",
          dir / "a.ts"});
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=200x150:rate=25", "-t", "1", "-c:v", "libx264",
          dir / "b.ts"});
  {
    std::ofstream both(dir / "ab.ts", std::ios::binary);
    for (const char* part : {"a.ts", "b.ts"}) both << std::ifstream(dir / part).rdbuf();
  }
  const CommandResult r = RunRetarget({"transcode", "-i", dir / "ab.ts", "-o", dir / "out.mp4"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const VideoProbe out = Probe(dir / "out.mp4");
  CHECK(out.frame_times.size() == 50);
  CHECK(out.width == 160);
  CHECK(out.height == 120);
  CHECK(r.err.find("25 frames changed size mid-stream and were fitted to 160x120") !=
        std::string::npos);
  // The second part, letterboxed: its picture agrees with ffmpeg's own scaling of it.
  const auto frames = DecodeWithFfmpeg(dir / "out.mp4");
  REQUIRE(frames.size() == 50);
  cv::Mat expected = DecodeWithFfmpeg(dir / "b.ts", 1)[0];
  cv::resize(expected, expected, {160, 120}, 0, 0, cv::INTER_AREA);
  CHECK(MeanAbsDiff(frames[25], expected) < 8.0);
}

TEST_CASE("Frames over the pixel cap are refused naming the size and the key",
          "[cli][bad_input][row15]") {
  TempDir dir;
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=1280x720:rate=25", "-frames:v", "2", "-c:v",
          "libx264", dir / "big.mp4"});
  const CommandResult r = RunRetarget({"transcode", "-i", dir / "big.mp4", "-o", dir / "out.mp4",
                                       "--set", "decode.max_megapixels=0.5"});
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("big.mp4: frames of 1280x720") != std::string::npos);
  CHECK(r.err.find("decode.max_megapixels") != std::string::npos);
  CHECK(OneLine(r.err));
  CHECK(dir.List() == std::vector<std::string>{"big.mp4"});
}

TEST_CASE("Non-square pixels keep their aspect", "[cli][bad_input][row15]") {
  TempDir dir;
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.4", "-vf", "setsar=4/3",
          "-c:v", "libx264", dir / "anamorphic.mp4"});
  REQUIRE(RunRetarget({"-q", "transcode", "-i", dir / "anamorphic.mp4", "-o", dir / "out.mp4"})
              .exit_code == 0);
  const CommandResult probe =
      RunCommand({"ffprobe", "-v", "error", "-show_entries", "stream=sample_aspect_ratio", "-of",
                  "csv=p=0", dir / "out.mp4"});
  CHECK(probe.out == "4:3\n");
}

// ---- Row 16: the process killed, the destination unwritable or full.

TEST_CASE("SIGTERM and SIGKILL halfway never touch the old output", "[cli][bad_input][row16]") {
  TempDir dir;
  const std::string in = dir / "long.mp4", out = dir / "out.mp4";
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=640x480:rate=25", "-t", "20", "-c:v", "libx264",
          "-preset", "ultrafast", in});
  std::ofstream(out) << "precious";
  const std::vector<std::string> argv{
      RetargetBinary(), "-q",    "transcode",         "-i", in, "-o", out,
      "--overwrite",    "--set", "encode.preset=slow"};
  SECTION("SIGTERM: stops between frames and cleans up") {
    const pid_t pid = SpawnWhenWriting(argv, dir, 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    CHECK(dir.List() == std::vector<std::string>{"long.mp4", "out.mp4"});
  }
  SECTION("SIGKILL: the temporary file stays hidden, and the next run removes it") {
    const pid_t pid = SpawnWhenWriting(argv, dir, 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    const auto left = dir.List();
    REQUIRE(left.size() == 3);
    CHECK(left[0].rfind(".out.retarget-tmp-" + std::to_string(pid) + "-", 0) == 0);
    const CommandResult again =
        RunRetarget({"-q", "transcode", "-i", in, "-o", out, "--overwrite"});
    INFO(again.err);
    CHECK(again.exit_code == 0);
    CHECK(dir.List() == std::vector<std::string>{"long.mp4", "out.mp4"});
  }
  if (dir.List().size() == 2 && fs::file_size(out) == 8) SUCCEED("the old output is intact");
}

TEST_CASE("An unwritable destination fails before any work", "[cli][bad_input][row16]") {
  TempDir dir;
  const std::string in = dir / "in.mp4";
  Ffmpeg(
      {"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.4", "-c:v", "libx264", in});
  std::ofstream(dir / "file") << "x";
  struct Case {
    std::string output, message;
    bool before_opening_the_input;
  };
  std::vector<Case> cases{
      {dir / "file/out.mp4", "file/out.mp4: folder " + (dir / "file") + " is not a folder", true},
      {dir / "none/out.mp4", "none/out.mp4: folder " + (dir / "none") + " does not exist", true},
      // Permissions let root in; the file system refuses it when the file is created.
      {"/proc/out.mp4", "/proc/out.mp4: cannot write in /proc: ", geteuid() != 0}};
  if (geteuid() != 0) {  // root writes into read-only folders
    fs::create_directory(dir / "locked");
    fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    cases.push_back({dir / "locked/out.mp4", "cannot write in " + (dir / "locked"), true});
  }
  for (const Case& c : cases) {
    INFO(c.output);
    const CommandResult r = RunRetarget({"transcode", "-i", in, "-o", c.output});
    CHECK(r.exit_code == 1);
    CHECK(r.err.find(c.message) != std::string::npos);
    if (c.before_opening_the_input) CHECK(OneLine(r.err));
  }
  CHECK_FALSE(fs::exists("/proc/out.mp4"));
}

TEST_CASE("A full disk fails the run and leaves nothing, the old output intact",
          "[cli][bad_input][row16]") {
  // The file size limit (RLIMIT_FSIZE, as `ulimit -f` or `prlimit` set it) fails writes with
  // EFBIG as a full disk fails them with ENOSPC, without root or a file system of its own.
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4", out = dir / "out.mp4";
  WriteMovingFaceClip(clip, Small(), 60, true);
  std::ofstream(out) << "precious";
  // A lossless video fills the limit; with a report and a tiny video, the report does.
  const std::string report = dir / "frames.jsonl";
  for (const bool video : {true, false}) {
    INFO((video ? "video" : "report"));
    std::vector<std::string> argv{"prlimit",
                                  video ? "--fsize=100000" : "--fsize=40000",
                                  RetargetBinary(),
                                  "-q",
                                  "--input",
                                  clip,
                                  "--rig",
                                  rig.string(),
                                  "-o",
                                  out,
                                  "--overwrite",
                                  "--set",
                                  video ? "encode.crf=0" : "encode.crf=51"};
    if (!video) argv.insert(argv.end(), {"--report", report});
    const CommandResult r = RunCommand(argv);
    CHECK(r.exit_code == 1);
    // The write that fails may be a frame's or the file's end (the index, the faststart
    // pass): the message names the file and the reason either way.
    CHECK(r.err.rfind("retarget: error: " + (video ? out : report) + ": ", 0) == 0);
    CHECK(r.err.find(": File too large\n") == r.err.size() - 17);
    CHECK(OneLine(r.err));
    CHECK(dir.List() == std::vector<std::string>{"out.mp4", "ref.mp4", "rig"});
    CHECK(fs::file_size(out) == 8);
  }
}

// ---- Row 17: broken rigs, through the binary, before any decoding.

TEST_CASE("A broken rig fails before decoding, naming the file and key",
          "[cli][bad_input][row17]") {
  TempDir dir;
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 5, false);
  const fs::path rig = dir.path() / "rig";
  const std::string yaml = (rig / "rig.yaml").string();
  // A rig is configuration (exit 2); the landmark model is the installation (exit 1).
  auto check = [&](const std::string& message, int exit_code = 2, bool before_decoding = true) {
    const CommandResult r =
        RunRetarget({"--input", clip, "--rig", rig.string(), "-o", dir / "out.mp4"});
    INFO(r.err);
    CHECK(r.exit_code == exit_code);
    CHECK(r.err.find(message) != std::string::npos);
    if (before_decoding) CHECK(r.err.find("decode: info") == std::string::npos);
    CHECK(r.err.find("retarget: error") == r.err.rfind("retarget: error"));  // one error
    CHECK_FALSE(fs::exists(dir / "out.mp4"));
  };
  SECTION("no rig.yaml") {
    fs::create_directories(rig);
    check(yaml + ": no such file");
  }
  SECTION("not YAML") {
    WriteMirrorRig(rig, kGeneratedPhoto);
    std::ofstream(yaml) << "images: [unclosed\n";
    check(yaml + ": ");
  }
  SECTION("nested ten thousand deep") {
    WriteMirrorRig(rig, kGeneratedPhoto);
    std::ofstream(yaml) << std::string(10000, '[') << std::string(10000, ']') << "\n";
    check(yaml + ": ");
  }
  SECTION("a photo that is missing") {
    WriteMirrorRig(rig, kGeneratedPhoto);
    fs::path photo;
    for (const auto& e : fs::directory_iterator(rig))
      if (e.path().extension() == ".png") photo = e.path();
    fs::remove(photo);
    check(photo.filename().string() + ": no such file");
  }
  SECTION("wrong point count") {
    WriteMirrorRig(rig, kGeneratedPhoto);
    fs::path pts;
    for (const auto& e : fs::directory_iterator(rig))
      if (e.path().extension() == ".pts") pts = e.path();
    WritePts(pts.string(), Points(67, {10, 10}), 0);
    check("has 67 points");
  }
  SECTION("a bad landmark model") {
    WriteMirrorRig(rig, kGeneratedPhoto);
    std::ofstream(dir / "model.dat") << "not a model";
    ::setenv("RETARGET_LANDMARK_MODEL", (dir / "model.dat").c_str(), 1);
    // The model loads while the rig and the decoder open: an unusable one is found then,
    // still before frame 0.
    check(dir / "model.dat" + ": not a usable landmark model", 1, false);
    ::setenv("RETARGET_LANDMARK_MODEL", (dir / "missing.dat").c_str(), 1);
    check(dir / "missing.dat" + ": the 68-point landmark model is missing", 1);
    ::unsetenv("RETARGET_LANDMARK_MODEL");
  }
}

}  // namespace retarget

namespace retarget {

TEST_CASE("A range or a segment that names no frames is refused before any work",
          "[cli][bad_input][row18]") {
  TempDir dir;
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 20, false);  // 20 frames
  const fs::path rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args{"--input", clip, "--rig", rig.string(), "-o", dir / "out.mp4"};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunRetarget(args);
  };
  SECTION("a range past the clip's end") {
    const CommandResult r = run({"--range", "5000:6000"});
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--range 5000:6000: the clip has 20 frames (0-19)") != std::string::npos);
    CHECK(r.err.find("rig: info") == std::string::npos);  // before the rig loads
    CHECK_FALSE(fs::exists(dir / "out.mp4"));
    CHECK(run({"--range", "20:"}).exit_code == 2);  // starting at the end: no frame either
  }
  SECTION("a range that ends past the clip's end is clipped, and said") {
    const CommandResult r = run({"--range", "15:6000"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.err.find("ends past the clip's 20 frames: frames 15-19 are written") !=
          std::string::npos);
    CHECK(Probe(dir / "out.mp4").frame_times.size() == 5);
  }
  SECTION("a segment that is not a whole number from 0") {
    for (const auto& [given, message] :
         {std::pair<std::string, std::string>{"-1", "--segment -1: segments are numbered from 0"},
          {"abc", "--segment abc: a segment is a whole number from 0"},
          {"1.5", "--segment 1.5: a segment is a whole number from 0"}}) {
      const CommandResult r = RunRetarget({"--plan", dir / "plan.json", "--segment", given});
      INFO(given << ": " << r.err);
      CHECK(r.exit_code == 2);
      CHECK(r.err.find(message) != std::string::npos);
    }
  }
}

}  // namespace retarget
