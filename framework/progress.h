// The progress line on a terminal: frames done (of expected), percentage, fps and ETA,
// redrawn at most ten times a second.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace retarget {

// "frame 120/250  48%  31.2 fps  ETA 0:04"; total <= 0 leaves out the share and the ETA.
std::string FormatProgress(int64_t done, int64_t total, double elapsed_s);

// "1:02:03" or "2:03".
std::string FormatDuration(double seconds);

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
