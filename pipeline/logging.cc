#include "pipeline/logging.h"

#include <spdlog/sinks/base_sink.h>

#include <cstdio>
#include <mutex>

namespace retarget {
namespace {

std::mutex& TerminalMutex() {
  static std::mutex m;
  return m;
}
bool g_status_enabled = false;
std::string g_status_text;

// Writes log lines to stderr, keeping the status line below them.
class StderrSink : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    std::lock_guard lock(TerminalMutex());
    if (g_status_enabled && !g_status_text.empty()) std::fputs("\r\033[K", stderr);
    std::fwrite(formatted.data(), 1, formatted.size(), stderr);
    if (g_status_enabled && !g_status_text.empty()) std::fputs(g_status_text.c_str(), stderr);
    std::fflush(stderr);
  }
  void flush_() override { std::fflush(stderr); }
};

std::shared_ptr<spdlog::sinks::sink> SharedSink() {
  static auto sink = [] {
    auto s = std::make_shared<StderrSink>();
    s->set_pattern("retarget: %n: %^%l%$: %v");
    return s;
  }();
  return sink;
}

spdlog::level::level_enum g_level = spdlog::level::info;

}  // namespace

void SetLogLevel(spdlog::level::level_enum level) {
  g_level = level;
  spdlog::apply_all([level](const std::shared_ptr<spdlog::logger>& l) { l->set_level(level); });
}

std::shared_ptr<spdlog::logger> StageLogger(std::string_view name) {
  const std::string key(name);
  if (auto existing = spdlog::get(key)) return existing;
  auto logger = std::make_shared<spdlog::logger>(key, SharedSink());
  logger->set_level(g_level);
  try {
    spdlog::register_logger(logger);
  } catch (const spdlog::spdlog_ex&) {  // registered by another thread meanwhile
    if (auto existing = spdlog::get(key)) return existing;
  }
  return logger;
}

namespace status_line {

void Enable(bool on) {
  std::lock_guard lock(TerminalMutex());
  g_status_enabled = on;
}

bool Enabled() {
  std::lock_guard lock(TerminalMutex());
  return g_status_enabled;
}

void Show(const std::string& text) {
  std::lock_guard lock(TerminalMutex());
  if (!g_status_enabled) return;
  g_status_text = text;
  std::fputs("\r\033[K", stderr);
  std::fputs(text.c_str(), stderr);
  std::fflush(stderr);
}

void Clear() {
  std::lock_guard lock(TerminalMutex());
  if (!g_status_enabled || g_status_text.empty()) return;
  g_status_text.clear();
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
}

}  // namespace status_line
}  // namespace retarget
