#include "app/libav_log.h"

extern "C" {
#include <libavutil/log.h>
}

#include <cstdio>
#include <string>

#include "pipeline/logging.h"

namespace retarget {
namespace {

void Callback(void* avcl, int level, const char* format, va_list args) {
  if (level > AV_LOG_VERBOSE) return;
  static auto log = StageLogger("libav");
  const spdlog::level::level_enum ours = level <= AV_LOG_FATAL     ? spdlog::level::err
                                         : level <= AV_LOG_ERROR   ? spdlog::level::debug
                                         : level <= AV_LOG_WARNING ? spdlog::level::debug
                                                                   : spdlog::level::trace;
  if (!log->should_log(ours)) return;
  char line[1024];
  int prefix = 1;
  av_log_format_line2(avcl, level, format, args, line, sizeof(line), &prefix);
  std::string text(line);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (!text.empty()) log->log(ours, "{}", text);
}

}  // namespace

void BridgeLibavLog() { av_log_set_callback(Callback); }

}  // namespace retarget
