// Latency measured from outside (scripts/bench-live, the live tests): a clip stamped with a
// frame counter is sent in real time over loopback TCP (MPEG-TS) to a process under test,
// whose output stream is read back as it arrives; each counter's arrival against its sending
// is the latency. The same harness through a plain ffmpeg relay (decode, x264 zerolatency)
// gives the floor.
#pragma once

#include <opencv2/core.hpp>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace retarget::testing {

using Clock = std::chrono::steady_clock;

// A frame's number as a row of black and white blocks across the top-left corner, between a
// white start block and a black end block; readable after lossy coding. -1: unreadable.
void StampCounter(cv::Mat& bgr, int counter);
int ReadCounter(const cv::Mat& bgr);

struct StampedClip {
  std::string path;  // H.264 without B-frames in MPEG-TS
  int frames = 0;
  double fps = 0;
};
// Up to `max_frames` of `source`, each stamped with its number, letterboxed into `size` when
// one is given.
StampedClip WriteStampedClip(const std::string& source, const std::string& path, int max_frames,
                             cv::Size size = {});

// A child process (no shell, its output to `log` when given).
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv, const std::string& log = "");
  ~Child();  // killed if still running
  // The exit code, or -1 when it has not ended within `timeout_s` (it is then left running).
  int Wait(double timeout_s);
  void Signal(int sig);
  int pid() const { return pid_; }

 private:
  int pid_ = -1;
  int status_ = -1;
  bool ended_ = false;
};

struct SendLog {
  std::vector<Clock::time_point> sent;  // per frame
  Clock::time_point done;
  std::string error;  // empty: every frame was sent
};
struct SendOptions {
  int frames = -1;    // the clip's first frames only (-1: all)
  double hold_s = 0;  // then stay connected and silent this long (a stalled sender)
};
// Connects to `url` (retrying until `connect_timeout_s`) and sends the clip's packets at
// their own pace, as a camera or `ffmpeg -re` would.
SendLog SendInRealTime(const StampedClip& clip, const std::string& url, double connect_timeout_s,
                       SendOptions send = {});

struct ReceiveLog {
  std::map<int, Clock::time_point> arrived;  // counter -> first arrival
  int frames = 0, unreadable = 0;
  Clock::time_point ended;
  std::string error;
};
// Listens on `listen_url` (tcp://127.0.0.1:P) and reads the stream to its end.
ReceiveLog ReceiveStream(const std::string& listen_url, double timeout_s);

struct LatencyReport {
  int sent = 0, received = 0;
  double median_s = NAN, p95_s = NAN;
  double end_after_sender_s = NAN;  // the process under test's end after the last frame sent
};
LatencyReport Compare(const SendLog& sent, const ReceiveLog& received, Clock::time_point ended);

// A free loopback TCP port.
int FreePort();
// tcp://127.0.0.1:P?listen=1 (wait for a sender there) and tcp://127.0.0.1:P (connect).
std::string ListenUrl(int port);
std::string ConnectUrl(int port);

}  // namespace retarget::testing
