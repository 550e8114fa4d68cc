// Logging: one spdlog logger per stage, all writing to one stderr sink that knows about the
// progress line (a message clears it, prints, and the line is drawn again).
//
// Levels: -q shows errors only; the default shows warnings and one INFO line per stage;
// -v adds DEBUG (per-frame detail, the effective configuration, solver summaries).
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <string_view>

namespace retarget {

// Sets the level of every logger, existing and future.
void SetLogLevel(spdlog::level::level_enum level);

// The logger named `name`, created on first use on the shared stderr sink.
std::shared_ptr<spdlog::logger> StageLogger(std::string_view name);

// The progress line at the bottom of a terminal: Show() replaces it, Clear() removes it.
// Both are no-ops unless Enable(true) was called (stderr is a terminal and not -q).
namespace status_line {
void Enable(bool on);
bool Enabled();
void Show(const std::string& text);
void Clear();
}  // namespace status_line

// Logs a warning for `key` at most `limit` times, then once that more were suppressed.
class RateLimitedWarning {
 public:
  explicit RateLimitedWarning(int limit = 5) : limit_(limit) {}
  template <class... Args>
  void Warn(spdlog::logger& log, fmt::format_string<Args...> format, Args&&... args) {
    ++count_;
    if (count_ <= limit_) {
      log.warn(format, std::forward<Args>(args)...);
    } else if (count_ == limit_ + 1) {
      log.warn("(further warnings of this kind are not shown)");
    }
  }
  int count() const { return count_; }

 private:
  int limit_;
  int count_ = 0;
};

}  // namespace retarget
