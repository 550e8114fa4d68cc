// The progress line on a terminal: frames done (of expected), percentage, fps and ETA,
// redrawn at most ten times a second.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "pipeline/frame.h"
#include "pipeline/runner.h"

namespace retarget {

// "frame 120/250  48%  31.2 fps  ETA 0:04"; total <= 0 leaves out the share and the ETA.
std::string FormatProgress(int64_t done, int64_t total, double elapsed_s);

// "1:02:03" or "2:03".
std::string FormatDuration(double seconds);

// "live 0:42  frame 1260  30.0 fps  latency 0.12 s  dropped 3".
std::string FormatLiveStatus(double elapsed_s, int64_t frame, double fps, double latency_s,
                             int64_t dropped);

// Delays in milliseconds, counted in a fixed histogram: flat memory over any run.
class LatencyHistogram {
 public:
  void Add(double seconds);
  LatencyFigures Figures() const;

 private:
  static constexpr int kMaxMs = 20000;
  std::vector<int64_t> counts_ = std::vector<int64_t>(kMaxMs + 1, 0);
  int64_t total_ = 0;
  double max_s_ = 0;
};

// A live run's status line, redrawn at most ten times a second: the frame rate over the last
// second, the latency of the last frame, the frames dropped so far (gaps in the frames' numbers).
class LiveStatus {
 public:
  void Update(const Frame& frame);
  void Finish();
  LatencyFigures latency() const { return histogram_.Figures(); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_draw_{};
  std::deque<std::chrono::steady_clock::time_point> last_second_;
  LatencyHistogram histogram_;
  int64_t last_index_ = -1, dropped_ = 0;
};

class Progress {
 public:
  explicit Progress(int64_t total_frames) : total_(total_frames) {}
  void Update(int64_t done);
  void Finish();

 private:
  int64_t total_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace retarget
