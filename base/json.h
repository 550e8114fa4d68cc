// JSON written by the project (the report, tracks): built as nlohmann objects, so text from
// users (expression names, file names) is always escaped and every line parses.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

namespace retarget {

// Keys in the order they are set: a line reads in the order the documentation lists them.
using Json = nlohmann::ordered_json;

// `value` rounded to `digits` decimals (written shortest: 12.30 as 12.3), null when it is
// not finite.
inline Json Rounded(double value, int digits) {
  if (!std::isfinite(value)) return nullptr;
  const double scale = std::pow(10.0, digits);
  return std::round(value * scale) / scale;
}

// `value` as a whole number in [lo, hi]; none when it is another type or out of the range.
// (nlohmann's get<int> converts a float unchecked: 2e115 into an int is undefined.)
inline std::optional<int64_t> WholeNumber(const Json& value, int64_t lo, int64_t hi) {
  if (value.is_number_unsigned()) {
    const uint64_t v = value.get<uint64_t>();
    if (v > static_cast<uint64_t>(INT64_MAX)) return std::nullopt;
    const auto s = static_cast<int64_t>(v);
    return s >= lo && s <= hi ? std::optional<int64_t>(s) : std::nullopt;
  }
  if (!value.is_number_integer()) return std::nullopt;
  const int64_t v = value.get<int64_t>();
  return v >= lo && v <= hi ? std::optional<int64_t>(v) : std::nullopt;
}

// One line, spaced as people write JSON: {"frame": 3, "points": [[1.5, 2]]}. Strings are
// escaped by nlohmann; invalid UTF-8 in them is replaced, never written.
inline void AppendLine(const Json& value, std::string& out) {
  if (value.is_object()) {
    out += '{';
    bool first = true;
    for (const auto& [key, item] : value.items()) {
      out += first ? "" : ", ";
      first = false;
      out += Json(key).dump(-1, ' ', false, Json::error_handler_t::replace) + ": ";
      AppendLine(item, out);
    }
    out += '}';
  } else if (value.is_array()) {
    out += '[';
    for (size_t i = 0; i < value.size(); ++i) {
      out += i ? ", " : "";
      AppendLine(value[i], out);
    }
    out += ']';
  } else {
    out += value.dump(-1, ' ', false, Json::error_handler_t::replace);
  }
}

inline std::string Line(const Json& value) {
  std::string out;
  AppendLine(value, out);
  return out;
}

}  // namespace retarget
