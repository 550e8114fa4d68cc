// The live path through the real binary, on loopback only (127.0.0.1), each case bounded in
// time: a stream in and a stream out, a file out stopped by Ctrl-C, a stalled sender, a file
// read --live, pipes in and out, and a v4l2loopback camera where one exists.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <signal.h>

#include <fstream>
#include <future>
#include <regex>
#include <thread>

#include "tests/testing/helpers.h"
#include "tests/testing/live_harness.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using namespace testing;

namespace {

// Under the tests' load (two suites on two cores) a few frames may drop; far more would be
// a live path that falls behind. Under the sanitizers the job runs about ten times slower
// than real time and a live run drops most frames, by design: there only what comes back is
// checked (in order, counted, the clean end), not its share.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kMostFramesBack = 0;
#else
constexpr double kMostFramesBack = 0.9;
#endif
// The job's end after its sender's, generous for a loaded machine (bench-live: 2 s).
constexpr double kEndsAfterSenderS = 5;

std::string Example() { return SourceDir() + "/examples/reference.mp4"; }
std::string Subject() { return SourceDir() + "/examples/subject"; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

// "120 frames (...)" of the summary line.
int SummaryFrames(const std::string& log) {
  std::smatch m;
  return std::regex_search(log, m, std::regex(R"(retarget: (\d+) frames \()")) ? std::stoi(m[1])
                                                                               : -1;
}

}  // namespace

TEST_CASE(
    "A stream in, a stream out: the frames come back in order, the job ends with the "
    "sender",
    "[live]") {
  TempDir dir;
  const StampedClip clip = WriteStampedClip(Example(), dir / "stamped.ts", 90);
  const int in = FreePort(), out = FreePort();
  auto received = std::async(std::launch::async, ReceiveStream, ListenUrl(out), 60.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  Child job({RetargetBinary(), "--input", ListenUrl(in), "--rig", Subject(), "-o", ConnectUrl(out),
             "--output-format", "mpegts"},
            dir / "job.log");
  const SendLog sent = SendInRealTime(clip, ConnectUrl(in), 60);
  const int code = job.Wait(30);
  const Clock::time_point ended = Clock::now();
  const ReceiveLog got = received.get();
  const std::string log = ReadFile(dir / "job.log");
  INFO(log);
  REQUIRE(sent.error.empty());
  REQUIRE(got.error.empty());
  CHECK(code == 0);
  const LatencyReport report = Compare(sent, got, ended);
  INFO(report.received << " of " << report.sent << " back, median latency " << report.median_s
                       << " s, ended " << report.end_after_sender_s << " s after the sender");
  CHECK(report.received >= kMostFramesBack * report.sent);
  CHECK(got.unreadable == 0);
  CHECK(report.end_after_sender_s < kEndsAfterSenderS);
  int last = -1;
  for (const auto& [counter, at] : got.arrived) {
    CHECK(counter > last);
    last = counter;
  }
  // What was dropped is said, and the rest was found online.
  CHECK(log.find("dropped, latency median") != std::string::npos);
  CHECK(log.find("rest found online") != std::string::npos);
  CHECK(SummaryFrames(log) == static_cast<int>(got.frames));
}

TEST_CASE("A live stream's sound comes through, in time with the pictures", "[live]") {
  TempDir dir;
  const int in = FreePort();
  Child job({RetargetBinary(), "--input", ListenUrl(in), "--rig", Subject(), "-o", dir / "out.mp4"},
            dir / "job.log");
  // The job listens once its rig is loaded: the sender is started again until it connects.
  int sent = -1;
  for (int attempt = 0; attempt < 100 && sent != 0; ++attempt) {
    if (attempt) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    Child sender({"ffmpeg", "-nostdin", "-v", "quiet", "-re", "-i", Example(), "-c:v", "libx264",
                  "-tune", "zerolatency", "-c:a", "aac", "-f", "mpegts", ConnectUrl(in)});
    sent = sender.Wait(30);
  }
  REQUIRE(sent == 0);
  const int code = job.Wait(30);
  const std::string log = ReadFile(dir / "job.log");
  INFO(log);
  REQUIRE(code == 0);
  CHECK(log.find("1 audio stream: aac copied") != std::string::npos);
  const VideoProbe out = Probe(dir / "out.mp4");
  REQUIRE(out.audio_streams == 1);
  REQUIRE(!out.frame_times.empty());
  // Sound and pictures start together and last as long (a frame or two of audio packets).
  CHECK(out.audio_starts[0] == Approx(out.video_start).margin(0.1));
  CHECK(out.audio_durations[0] ==
        Approx(out.frame_times.back() - out.frame_times.front()).margin(0.25));
}

TEST_CASE(
    "Ctrl-C ends a live run cleanly: the file plays to its last frame, the report is "
    "whole, exit 0",
    "[live][row19]") {
  TempDir dir;
  const StampedClip clip = WriteStampedClip(Example(), dir / "stamped.ts", 60);
  const int in = FreePort();
  Child job({RetargetBinary(), "--input", ListenUrl(in), "--rig", Subject(), "-o", dir / "out.mp4",
             "--report", dir / "report.jsonl"},
            dir / "job.log");
  // The sender stays connected after its frames: only the signal ends the job.
  auto sent = std::async(std::launch::async, SendInRealTime, clip, ConnectUrl(in), 60.0,
                         SendOptions{-1, 8.0});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  // Frames are flowing once the output's temporary file exists; then some more.
  for (int i = 0; i < 600 && dir.List().size() < 4; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  const auto signalled = Clock::now();
  job.Signal(SIGINT);
  const int code = job.Wait(20);
  const double took = std::chrono::duration<double>(Clock::now() - signalled).count();
  const std::string log = ReadFile(dir / "job.log");
  INFO(log);
  CHECK(code == 0);
  CHECK(took < kEndsAfterSenderS);
  REQUIRE(fs::exists(dir / "out.mp4"));
  const int frames = SummaryFrames(log);
  CHECK(frames > 10);
  // Every frame the summary counts is in the file, decodable, and in the report.
  CHECK(static_cast<int>(DecodeWithFfmpeg(dir / "out.mp4").size()) == frames);
  CHECK(static_cast<int>(ReadLines(dir / "report.jsonl").size()) == frames);
  CHECK(log.find("stopped") != std::string::npos);
  sent.wait();
}

TEST_CASE("A sender that stalls ends the job after --input-timeout, its output finished",
          "[live][row19]") {
  TempDir dir;
  const StampedClip clip = WriteStampedClip(Example(), dir / "stamped.ts", 30);
  const int in = FreePort();
  Child job({RetargetBinary(), "--input", ListenUrl(in), "--rig", Subject(), "-o", dir / "out.mkv",
             "--input-timeout", "1"},
            dir / "job.log");
  const SendLog sent = SendInRealTime(clip, ConnectUrl(in), 60, SendOptions{-1, 10.0});
  REQUIRE(sent.error.empty());
  // SendInRealTime returned after its silence: the job had ended well before.
  const int code = job.Wait(1);
  const std::string log = ReadFile(dir / "job.log");
  INFO(log);
  CHECK(code == 0);
  CHECK(log.find("the input stalled: nothing arrived for 1 s") != std::string::npos);
  CHECK(static_cast<int>(DecodeWithFfmpeg(dir / "out.mkv").size()) == SummaryFrames(log));
}

TEST_CASE("A file read with --live: at its own frame rate, once, the rest found online",
          "[live][row19]") {
  TempDir dir;
  const auto start = Clock::now();
  const CommandResult r = RunRetarget({"--input", Example(), "--rig", Subject(), "-o",
                                       dir / "out.mp4", "--live", "--range", "0:30"});
  INFO(r.err);
  // A range needs a file read twice.
  CHECK(r.exit_code != 0);
  CHECK(r.err.find("--range needs a file read twice") != std::string::npos);
  const CommandResult live =
      RunRetarget({"--input", Example(), "--rig", Subject(), "-o", dir / "out.mp4", "--live"});
  const double took = std::chrono::duration<double>(Clock::now() - start).count();
  INFO(live.err);
  REQUIRE(live.exit_code == 0);
  const VideoProbe in = Probe(Example()), out = Probe(dir / "out.mp4");
  const double duration = in.frame_times.back() - in.frame_times.front();
  CHECK(took > 0.9 * duration);  // paced, not as fast as it can
  CHECK(double(out.frame_times.size()) >= kMostFramesBack * double(in.frame_times.size()));
  CHECK(out.audio_streams == in.audio_streams);  // a file's sound is carried over
  CHECK(live.err.find("first pass") == std::string::npos);
  CHECK(live.err.find("rest found online") != std::string::npos);
}

TEST_CASE("Standard input to standard output (- and -o - with --output-format nut)", "[live]") {
  TempDir dir;
  // A pipe is live: fed at the clip's pace (-re), as a camera would; fed faster, frames drop.
  const CommandResult r = RunCommand(
      {"bash", "-c",
       fmt::format("set -o pipefail; ffmpeg -nostdin -v error -re -i '{}' -an -c copy -f nut - | "
                   "'{}' -q --input - --rig '{}' -o - --output-format nut > '{}'",
                   Example(), RetargetBinary(), Subject(), dir / "out.nut")});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(double(Probe(dir / "out.nut").frame_times.size()) >=
        kMostFramesBack * double(Probe(Example()).frame_times.size()));
}

TEST_CASE("A v4l2loopback camera as the output", "[live]") {
  std::string device;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/sys/class/video4linux", ec)) {
    const std::string name = ReadFile((entry.path() / "name").string());
    if (name.find("Loopback") != std::string::npos || name.find("Dummy") != std::string::npos)
      device = "/dev/" + entry.path().filename().string();
  }
  if (device.empty()) {
    ReportSkipped("no v4l2loopback device here (modprobe v4l2loopback makes one)");
    return;
  }
  const CommandResult r = RunRetarget(
      {"--input", Example(), "--rig", Subject(), "-o", device, "--output-format", "v4l2"});
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.err.find("raw yuv420p") != std::string::npos);
}

}  // namespace retarget
