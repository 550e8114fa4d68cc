#include "framework/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "framework/logging.h"

namespace retarget {

std::string FormatDuration(double seconds) {
  const auto s = static_cast<int64_t>(std::max(0.0, std::round(seconds)));
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

std::string FormatProgress(int64_t done, int64_t total, double elapsed_s) {
  const double fps = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  if (total <= 0 || done > total) return fmt::format("frame {}  {:.1f} fps", done, fps);
  const double share = static_cast<double>(done) / static_cast<double>(total);
  std::string eta = fps > 0 ? FormatDuration(static_cast<double>(total - done) / fps) : "?";
  return fmt::format("frame {}/{}  {:3.0f}%  {:.1f} fps  ETA {}", done, total, share * 100.0, fps,
                     eta);
}

void Progress::Update(int64_t done) {
  if (!status_line::Enabled()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  status_line::Show(
      FormatProgress(done, total_, std::chrono::duration<double>(now - start_).count()));
}

void Progress::Finish() { status_line::Clear(); }

}  // namespace retarget
