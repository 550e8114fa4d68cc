#include "pipeline/frame_range.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>

#include "base/error.h"

namespace retarget {

FrameRange::Place FrameRange::PlaceOf(int64_t index, int64_t pts, const StreamInfo& stream) const {
  if (unit == Unit::kFrames) {
    const double at = static_cast<double>(index);
    if (at >= end) return Place::kAfter;
    if (at >= begin) return Place::kInside;
    return at >= begin - static_cast<double>(warm_up_frames) ? Place::kWarmUp : Place::kBefore;
  }
  // A tolerance far below any frame's duration, so 12.5 s is the frame at pts 12.5 s exactly.
  constexpr double kEpsilon = 1e-9;
  const double t = static_cast<double>(pts) * stream.time_base.value();
  if (t >= end - kEpsilon) return Place::kAfter;
  if (t >= begin - kEpsilon) return Place::kInside;
  const double rate = stream.frame_rate.valid() ? stream.frame_rate.value() : 30.0;
  return t >= begin - static_cast<double>(warm_up_frames) / rate - kEpsilon ? Place::kWarmUp
                                                                            : Place::kBefore;
}

std::string FrameRange::ToString() const {
  const char* suffix = unit == Unit::kSeconds ? "s" : "";
  const std::string from = fmt::format("{}{}", begin, suffix);
  if (std::isinf(end)) return from + ":";
  return fmt::format("{}:{}{}", from, end, suffix);
}

namespace {

// One side of a range: a non-negative number, with "s" for seconds; false if malformed.
bool ParseBound(std::string text, double* value, bool* seconds) {
  *seconds = !text.empty() && text.back() == 's';
  if (*seconds) text.pop_back();
  if (text.empty()) return false;
  char* rest = nullptr;
  *value = std::strtod(text.c_str(), &rest);
  if (*rest || !std::isfinite(*value) || *value < 0) return false;
  return *seconds || *value == std::floor(*value);  // frames are whole
}

}  // namespace

FrameRange ParseFrameRange(const std::string& text, const std::string& option) {
  const auto bad = [&](const std::string& why) {
    return ConfigError(
        fmt::format("{} {}: {} (expected A:B in frames, e.g. 0:750, or in "
                    "seconds, e.g. 12.5s:30s; A: runs to the end)",
                    option, text, why));
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw bad("not one A:B");
  FrameRange range;
  bool begin_s = false, end_s = false;
  if (!ParseBound(text.substr(0, colon), &range.begin, &begin_s)) throw bad("bad start");
  const std::string end = text.substr(colon + 1);
  if (!end.empty()) {
    if (!ParseBound(end, &range.end, &end_s)) throw bad("bad end");
    if (begin_s != end_s) throw bad("both ends in frames or both in seconds");
    if (range.end <= range.begin) throw bad("the end must come after the start");
  }
  range.unit = begin_s ? FrameRange::Unit::kSeconds : FrameRange::Unit::kFrames;
  return range;
}

}  // namespace retarget
