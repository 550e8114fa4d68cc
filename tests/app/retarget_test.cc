// The whole job through the binary on a real face moved along a path (cross-identity: the
// rig is made from another photo): output, frames, timestamps, audio, report, and that only
// the face changes.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <sstream>

#include "stages/rig/pts_io.h"
#include "stages/track/track_io.h"
#include "tests/testing/helpers.h"
#include "tests/testing/moving_face.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/test_photos.h"
#include "tests/testing/turning_head.h"

namespace retarget {
using namespace testing;

namespace {

MovingFaceOptions Small() { return SmallFaceClip({480, 360}, 140); }

}  // namespace

TEST_CASE("The main job: the face replaced, everything else kept", "[cli][retarget]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 45);
  // Default output beside the input, with the report.
  const CommandResult r =
      RunRetarget({"--input", clip, "--rig", rig.string(), "--report", dir / "frames.jsonl",
                   "--plot", dir / "pose.png", "--debug-video", dir / "debug.mp4"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string out = dir / "ref.retargeted.mp4";
  REQUIRE(fs::exists(out));
  const VideoProbe pin = Probe(clip), pout = Probe(out);
  REQUIRE(pout.frame_times.size() == pin.frame_times.size());
  for (size_t i = 0; i < pin.frame_times.size(); ++i)
    CHECK(pout.frame_times[i] == Approx(pin.frame_times[i]).margin(1e-4));
  CHECK(pout.r_frame_rate == pin.r_frame_rate);
  REQUIRE(pout.audio_streams == 1);
  CHECK(pout.audio_durations[0] == Approx(pin.audio_durations[0]).margin(0.04));
  const auto lines = ReadLines(dir / "frames.jsonl");
  REQUIRE(lines.size() == 45);
  for (size_t i = 0; i < lines.size(); ++i) {
    INFO(lines[i].substr(0, 120));
    CHECK(lines[i].rfind("{\"frame\": " + std::to_string(i) + ", \"pts\": ", 0) == 0);
    CHECK(lines[i].find("\"status\": \"ok\"") != std::string::npos);
    CHECK(lines[i].find("\"expression\": {\"neutral\": 1.0}") != std::string::npos);
    CHECK(lines[i].find("\"stage_ms\": {\"decode\": ") != std::string::npos);
  }
  CHECK(r.err.find("45 frames (45 ok)") != std::string::npos);
  CHECK(fs::file_size(dir / "pose.png") > 5000);      // the --plot picture
  const VideoProbe debug = Probe(dir / "debug.mp4");  // the --debug-video mosaic
  CHECK(debug.frame_times.size() == 45);
  CHECK(debug.width == pin.width);
  // Running again refuses to replace it.
  CHECK(RunRetarget({"--input", clip, "--rig", rig.string()}).exit_code == 1);
}

TEST_CASE("Colours converted only where the stages look give the output of whole frames",
          "[cli][retarget]") {
  // A run converts each frame to BGR only around the face (the compositor's reads, the
  // encoder's); one with --debug-video (which shows whole frames) converts them all.
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 15, false);
  // H.264 takes the decoded picture outside the face; FFV1 (BGR) converts the whole frame
  // back, on demand; Poisson blending reads about the face's edge.
  for (const auto& extra :
       {std::vector<std::string>{"-o", "out.mp4"},
        {"-o", "out.mkv", "--set", "encode.codec=ffv1", "--set", "composite.mode=poisson"}}) {
    const std::string name = extra[1];
    INFO(name);
    std::vector<std::string> part = {
        "-q", "--input", clip, "--rig", rig.string(), "-o", dir / ("part_" + name)};
    part.insert(part.end(), extra.begin() + 2, extra.end());
    std::vector<std::string> whole = part;
    whole[6] = dir / ("whole_" + name);
    whole.insert(whole.end(), {"--debug-video", dir / ("debug_" + name + ".mp4")});
    const CommandResult a = RunRetarget(part), b = RunRetarget(whole);
    INFO(a.err << b.err);
    REQUIRE(a.exit_code == 0);
    REQUIRE(b.exit_code == 0);
    const auto from_part = DecodeWithFfmpeg(dir / ("part_" + name));
    const auto from_whole = DecodeWithFfmpeg(dir / ("whole_" + name));
    REQUIRE(from_part.size() == 15);
    REQUIRE(from_whole.size() == 15);
    for (size_t i = 0; i < from_part.size(); ++i)
      CHECK(cv::norm(from_part[i], from_whole[i], cv::NORM_INF) == 0);
  }
}

TEST_CASE("Only the face changes: lossless output outside the face equals the input",
          "[cli][retarget]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 20, false);
  const CommandResult r =
      RunRetarget({"-q", "--input", clip, "--rig", rig.string(), "-o", dir / "out.mkv", "--set",
                   "encode.codec=ffv1", "--report", dir / "frames.jsonl"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  REQUIRE(RunRetarget({"-q", "transcode", "-i", clip, "-o", dir / "plain.mkv", "--set",
                       "encode.codec=ffv1"})
              .exit_code == 0);
  const auto replaced = DecodeWithFfmpeg(dir / "out.mkv");
  const auto plain = DecodeWithFfmpeg(dir / "plain.mkv");
  REQUIRE(replaced.size() == 20);
  REQUIRE(plain.size() == 20);
  const auto lines = ReadLines(dir / "frames.jsonl");
  for (int i = 0; i < 20; ++i) {
    INFO("frame " << i);
    // The face region: the outline the report says the face was drawn in, with a pixel's
    // margin for its rasterization.
    const size_t at = lines[i].find("\"outline\": ");
    REQUIRE(at != std::string::npos);
    const std::string outline = lines[i].substr(at + 11, lines[i].find("]]", at) + 2 - at - 11);
    const TrackedFace drawn =
        ParseTrackLine("{\"frame\": 0, \"points\": " + outline + "}", "report");
    std::vector<cv::Point2f> f(drawn.points.begin(), drawn.points.end());
    cv::Rect face = cv::boundingRect(f);
    face = cv::Rect(face.x - 4, face.y - 4, face.width + 8, face.height + 8);
    cv::Mat outside = cv::Mat::ones(plain[i].size(), CV_8U) * 255;
    cv::rectangle(outside, face, 0, -1);
    cv::Mat diff;
    cv::absdiff(replaced[i], plain[i], diff);
    cv::Mat changed;
    cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
    changed.setTo(0, outside == 0);
    CHECK(cv::countNonZero(changed) == 0);                          // untouched outside the face
    CHECK(cv::mean(diff(face & cv::Rect(0, 0, 480, 360)))[1] > 3);  // replaced inside
  }
}

TEST_CASE("retarget track writes a track that drives the job like the tracker", "[cli][retarget]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 15, false);
  const CommandResult t = RunRetarget({"track", "-i", clip, "-o", dir / "track.jsonl"});
  INFO(t.err);
  REQUIRE(t.exit_code == 0);
  const auto lines = ReadLines(dir / "track.jsonl");
  REQUIRE(lines.size() == 15);
  const TrackedFace first = ParseTrackLine(lines[0], "track");
  CHECK(first.points.size() == 68);
  CHECK(first.angles.has_value());
  CHECK(first.confidence > 0.3);
  const CommandResult r =
      RunRetarget({"-q", "--input", clip, "--rig", rig.string(), "--track-file",
                   dir / "track.jsonl", "--report", dir / "frames.jsonl", "-o", dir / "o.mp4"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(ReadLines(dir / "frames.jsonl").size() == 15);
}

TEST_CASE("retarget track follows a head that starts turned away back to the clip's first frame",
          "[cli][retarget][track]") {
  // Turned 85 degrees at first, past even the CNN detector's reach (about 75), the head is
  // found only some frames in, as it turns to the camera; the track is followed back from
  // there (track_backfill.h).
  TempDir dir;
  const std::string clip = dir / "turned.mp4";
  const int frames = 24;
  const testing::TurningHead head("yaw=85", 4 * frames, false, true);
  WriteClip(clip, frames, 25, [&](int t) {
    Points truth;
    return head.Frame(t, &truth);
  });
  const CommandResult t = RunRetarget({"-v", "track", "-i", clip, "-o", dir / "track.jsonl"});
  INFO(t.err);
  REQUIRE(t.exit_code == 0);
  CHECK(t.err.find("faces followed back from where first found") != std::string::npos);
  const auto lines = ReadLines(dir / "track.jsonl");
  REQUIRE(lines.size() == size_t(frames));
  for (int f = 0; f < frames; ++f) CHECK(ParseTrackLine(lines[f], "track").frame == f);
  // Turned, the far side's jaw points are flagged hidden (and only they); facing the camera
  // at the end, none is.
  auto hidden = [&](int f) {
    std::vector<int> out;
    const PointTrust trust = ParseTrackLine(lines[f], "track").trust;
    for (size_t k = 0; k < trust.hidden.size(); ++k)
      if (trust.hidden[k]) out.push_back(int(k));
    return out;
  };
  // Where the track reads the head turned 40-70 degrees (at 85 the far side is all hidden).
  int at = -1;
  for (int f = 0; f < frames && at < 0; ++f)
    if (const auto a = ParseTrackLine(lines[f], "track").angles;
        a && std::abs(a->yaw_deg) >= 40 && std::abs(a->yaw_deg) <= 70)
      at = f;
  REQUIRE(at >= 0);
  const std::vector<int> turned = hidden(at);
  INFO("hidden at frame " << at << ": " << turned.size());
  REQUIRE_FALSE(turned.empty());
  const bool left = turned.front() <= 7;
  for (int k : turned) CHECK((left ? k <= 7 : k >= 9 && k <= 16));
  CHECK(hidden(frames - 1).empty());
}

TEST_CASE("Two photos in a scheme of one's own: render by points and the job by a track",
          "[cli][retarget][rig]") {
  TempDir dir;
  // The shipped portrait and its mirror, their 68 points declared a custom scheme: nothing
  // iBUG-specific (no mean face, no features) can help.
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  MakeCustomScheme(rig);
  const CommandResult check = RunRetarget({"rig", "check", rig.string()});
  INFO(check.out << check.err);
  REQUIRE(check.exit_code == 0);
  CHECK(check.out.find("head angles from two views, depth assumed") != std::string::npos);
  CHECK(check.out.find("not render at angles") != std::string::npos);
  // Angles are what two views cannot give: asked for, the reason.
  const CommandResult at =
      RunRetarget({"render", "--rig", rig.string(), "--yaw", "10", "-o", dir / "at.png"});
  CHECK(at.exit_code == 2);
  CHECK(at.err.find("needs head angles") != std::string::npos);
  CHECK(at.err.find("a third pose or control_points") != std::string::npos);
  // By reference points it renders.
  const TestPhoto photo = LoadTestPhoto(kShippedPhoto);
  REQUIRE(cv::imwrite(dir / "reference.png", photo.image));
  WritePts(dir / "reference.pts", photo.points, 0);
  const CommandResult by_points =
      RunRetarget({"render", "--rig", rig.string(), "--reference", dir / "reference.png",
                   "--reference-points", dir / "reference.pts", "-o", dir / "onto.png"});
  INFO(by_points.err);
  REQUIRE(by_points.exit_code == 0);
  cv::Mat diff;
  cv::absdiff(cv::imread(dir / "onto.png"), photo.image, diff);
  std::vector<cv::Point2f> as_float(photo.points.begin(), photo.points.end());
  CHECK(cv::mean(diff(cv::boundingRect(as_float)))[1] > 5);  // the face changed
  // The video job with an imported track: every frame drawn.
  const std::string clip = dir / "ref.mp4";
  WriteMovingFaceClip(clip, Small(), 15, false);
  REQUIRE(RunRetarget({"track", "-i", clip, "-o", dir / "track.jsonl"}).exit_code == 0);
  const CommandResult job = RunRetarget({"--input", clip, "--rig", rig.string(), "--track-file",
                                         dir / "track.jsonl", "-o", dir / "o.mp4"});
  INFO(job.err);
  REQUIRE(job.exit_code == 0);
  CHECK(job.err.find("15 frames (15 ok)") != std::string::npos);
}

TEST_CASE("Frames without a face follow track.on_lost", "[cli][retarget][row9]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "gap.mp4";
  WriteMovingFaceClip(clip, Small(), 30, false, 10, 20);  // no face in frames 10-19
  auto statuses = [&](const std::string& policy) {
    const std::string report = dir / ("r_" + policy + ".jsonl");
    const CommandResult r = RunRetarget({"-q", "--input", clip, "--rig", rig.string(), "-o",
                                         dir / ("o_" + policy + ".mp4"), "--report", report,
                                         "--set", "track.on_lost=" + policy});
    std::vector<std::string> s;
    for (const auto& line : ReadLines(report)) {
      const size_t at = line.find("\"status\": \"") + 11;
      s.push_back(line.substr(at, line.find('"', at) - at));
    }
    return std::make_pair(r, s);
  };
  const auto [hold, held] = statuses("hold");
  REQUIRE(hold.exit_code == 0);
  REQUIRE(held.size() == 30);
  CHECK(held[5] == "ok");
  CHECK(held[15] == "held");
  CHECK(held[25] == "ok");
  const auto [pass, passed] = statuses("passthrough");
  REQUIRE(pass.exit_code == 0);
  CHECK(passed[15] == "passthrough");
  CHECK(passed[25] == "ok");
  CHECK(Probe(dir / "o_passthrough.mp4").frame_times.size() == 30);
  const CommandResult fail = RunRetarget({"-q", "--input", clip, "--rig", rig.string(), "-o",
                                          dir / "o_fail.mp4", "--set", "track.on_lost=fail"});
  CHECK(fail.exit_code == 1);
  CHECK(fail.err.find("no face in frame 10 (track.on_lost: fail)") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "o_fail.mp4"));
}

}  // namespace retarget

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

namespace retarget {

TEST_CASE("SIGINT during the main job leaves nothing and keeps the old output",
          "[cli][retarget][row16]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string clip = dir / "ref.mp4";
  MovingFaceOptions o = Small();
  WriteMovingFaceClip(clip, o, 240, true);
  const std::string out = dir / "out.mp4";
  std::ofstream(out) << "precious";
  std::vector<std::string> argv{RetargetBinary(),
                                "-q",
                                "--input",
                                clip,
                                "--rig",
                                rig.string(),
                                "-o",
                                out,
                                "--report",
                                dir / "frames.jsonl",
                                "--overwrite",
                                "--set",
                                "encode.preset=slow"};
  const pid_t pid = SpawnWhenWriting(argv, dir, 2);  // video and report
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(dir.List() == std::vector<std::string>{"out.mp4", "ref.mp4", "rig"});
  CHECK(fs::file_size(out) == 8);
}

}  // namespace retarget
