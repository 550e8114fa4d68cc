// Live latency benchmark (issue 33), measured from outside: each clip, stamped with a frame
// counter and letterboxed into 1280x720, is sent in real time over loopback TCP (MPEG-TS)
//   - to `retarget --input tcp://127.0.0.1:P?listen=1 -o tcp://127.0.0.1:Q --output-format
//     mpegts` (the bundled example's subject), and
//   - to a plain ffmpeg relay (decode, x264 veryfast crf 18 zerolatency): the floor,
// and the output is read back as it arrives. Per run: frames sent and received, median and
// p95 latency (a counter's arrival against its sending), and how long after the last frame
// sent the process ended.
//   live_bench [RUNS=1] [CLIP...]   (default: the shared clips d0 d3 d10, 300 frames each)
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "base/statistics.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/helpers.h"
#include "tests/testing/live_harness.h"
#include "tests/testing/test_photos.h"

using namespace retarget;
using namespace retarget::testing;

namespace {

std::vector<std::string> g_args;

struct Figures {
  LatencyReport latency;
  int exit_code = -1;
  int frames_read = 0, unreadable = 0;  // by the receiver; counters it could not read
};

std::vector<std::string> Relay(int in, int out) {
  // Read as it comes (no probing backlog, no buffering), decoded on one thread (frame
  // threads hold frames back), as retarget reads a live input.
  return {"ffmpeg",
          "-nostdin",
          "-v",
          "error",
          "-probesize",
          "32",
          "-analyzeduration",
          "0",
          "-fpsprobesize",
          "3",
          "-threads",
          "1",
          "-i",
          ListenUrl(in),
          "-an",
          "-fps_mode",
          "passthrough",
          "-c:v",
          "libx264",
          "-preset",
          "veryfast",
          "-crf",
          "18",
          "-tune",
          "zerolatency",
          "-f",
          "mpegts",
          "-flush_packets",
          "1",
          ConnectUrl(out)};
}

std::vector<std::string> Retarget(int in, int out) {
  return {RetargetBinary(),
          "-q",
          "--input",
          ListenUrl(in),
          "--rig",
          SourceDir() + "/examples/subject",
          "-o",
          ConnectUrl(out),
          "--output-format",
          "mpegts"};
}

Figures RunOnce(const StampedClip& clip, bool floor, const std::string& log) {
  const int in = FreePort(), out = FreePort();
  auto received = std::async(std::launch::async, ReceiveStream, ListenUrl(out), 60.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the reader listens
  Child child(floor ? Relay(in, out) : Retarget(in, out), log);
  const SendLog sent = SendInRealTime(clip, ConnectUrl(in), 60);
  Figures f;
  f.exit_code = child.Wait(30);
  const Clock::time_point ended = Clock::now();
  const ReceiveLog got = received.get();
  if (!sent.error.empty()) fmt::print("  send: {}\n", sent.error);
  if (!got.error.empty()) fmt::print("  receive: {}\n", got.error);
  f.latency = Compare(sent, got, ended);
  f.frames_read = got.frames;
  f.unreadable = got.unreadable;
  return f;
}

void Print(const std::string& what, const Figures& f) {
  fmt::print(
      "  {:<9} sent {:4}  received {:4}  dropped {:3}  median {:.3f} s  p95 {:.3f} s  "
      "ended {:.2f} s after the sender  exit {}  (read {}, unreadable {})\n",
      what, f.latency.sent, f.latency.received, f.latency.sent - f.latency.received,
      f.latency.median_s, f.latency.p95_s, f.latency.end_after_sender_s, f.exit_code, f.frames_read,
      f.unreadable);
}

}  // namespace

TEST_CASE("live latency") {
  const int runs = g_args.empty() ? 1 : std::max(1, std::atoi(g_args[0].c_str()));
  std::vector<std::string> clips(g_args.size() > 1 ? g_args.begin() + 1 : g_args.end(),
                                 g_args.end());
  if (clips.empty()) {
    SKIP_WITHOUT_RESEARCH_VIDEOS();
    for (const char* name : {"d0", "d3", "d10"})
      clips.push_back(ResearchVideosDir() + "/" + name + ".mp4");
  }
  TempDir dir;
  std::vector<double> medians[2], p95s[2], ends[2];
  int sent_all = 0, received_all[2] = {0, 0};
  for (const std::string& source : clips) {
    const std::string name = std::filesystem::path(source).stem().string();
    const StampedClip clip = WriteStampedClip(source, dir / (name + ".ts"), 300, {1280, 720});
    fmt::print("{}: {} frames at {:.2f} fps, 1280x720\n", name, clip.frames, clip.fps);
    for (int run = 0; run < runs; ++run)
      for (int floor : {1, 0}) {
        const Figures f = RunOnce(clip, floor, dir / fmt::format("{}-{}-{}.log", name, floor, run));
        Print(floor ? "floor" : "retarget", f);
        medians[floor].push_back(f.latency.median_s);
        p95s[floor].push_back(f.latency.p95_s);
        ends[floor].push_back(f.latency.end_after_sender_s);
        received_all[floor] += f.latency.received;
        if (floor) sent_all += f.latency.sent;
      }
  }
  const double m0 = Median(medians[1]), m1 = Median(medians[0]);
  const double p0 = Median(p95s[1]), p1 = Median(p95s[0]);
  fmt::print(
      "\nmedians over runs: floor median {:.3f} s p95 {:.3f} s; retarget median {:.3f} s "
      "(+{:.3f}, target +0.1) p95 {:.3f} s (+{:.3f}, target +0.25); frames back {}/{} "
      "(floor {}/{}); ended {:.2f} s after the sender (target 2)\n",
      m0, p0, m1, m1 - m0, p1, p1 - p0, received_all[0], sent_all, received_all[1], sent_all,
      Median(ends[0]));
}

int main(int argc, char** argv) {
  g_args.assign(argv + 1, argv + argc);
  return testing::RunTestCases(argv[0]);
}
