// JSON written by the project (the report, tracks): built as nlohmann objects, so text from
// users (expression names, file names) is always escaped and every line parses.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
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
