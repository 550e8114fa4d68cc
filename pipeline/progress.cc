#include "pipeline/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pipeline/logging.h"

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

std::string FormatLiveStatus(double elapsed_s, int64_t frame, double fps, double latency_s,
                             int64_t dropped) {
  return fmt::format("live {}  frame {}  {:.1f} fps  latency {:.2f} s  dropped {}",
                     FormatDuration(elapsed_s), frame, fps, latency_s, dropped);
}

void LatencyHistogram::Add(double seconds) {
  const int ms = static_cast<int>(std::clamp(std::lround(seconds * 1000.0), 0L, long(kMaxMs)));
  ++counts_[ms];
  ++total_;
  max_s_ = std::max(max_s_, seconds);
}

LatencyFigures LatencyHistogram::Figures() const {
  LatencyFigures f;
  f.frames = total_;
  if (total_ == 0) return f;
  auto quantile = [&](double q) {
    const auto rank = static_cast<int64_t>(std::ceil(q * double(total_)));
    int64_t seen = 0;
    for (int ms = 0; ms <= kMaxMs; ++ms)
      if ((seen += counts_[ms]) >= std::max<int64_t>(1, rank)) return ms / 1000.0;
    return kMaxMs / 1000.0;
  };
  f.median_s = quantile(0.5);
  f.p95_s = quantile(0.95);
  f.max_s = max_s_;
  return f;
}

void LiveStatus::Update(const Frame& frame) {
  const auto now = std::chrono::steady_clock::now();
  const double latency = std::chrono::duration<double>(now - frame.arrived).count();
  histogram_.Add(latency);
  if (last_index_ >= 0 && frame.index > last_index_ + 1) dropped_ += frame.index - last_index_ - 1;
  last_index_ = frame.index;
  last_second_.push_back(now);
  while (now - last_second_.front() > std::chrono::seconds(1)) last_second_.pop_front();
  if (!status_line::Enabled() || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  status_line::Show(FormatLiveStatus(std::chrono::duration<double>(now - start_).count(),
                                     frame.index, double(last_second_.size()), latency, dropped_));
}

void LiveStatus::Finish() { status_line::Clear(); }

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
