#include "pipeline/options.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "pipeline/text.h"

namespace retarget {
namespace yaml_scalar {

std::string Where(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null() || mark.line < 0) return "";
  return fmt::format("line {}, column {}: ", mark.line + 1, mark.column + 1);
}

std::string Describe(const YAML::Node& node) {
  if (!node || node.IsNull()) return "nothing";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "'" + node.Scalar() + "'";
}

bool ParseInt(const YAML::Node& node, long long* out) {
  if (!node.IsScalar()) return false;
  const std::string& s = node.Scalar();
  const char* begin = s.data() + (s.size() > 1 && s[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

bool ParseReal(const YAML::Node& node, double* out) {
  if (!node.IsScalar()) return false;
  const std::string& s = node.Scalar();
  const char* begin = s.data() + (s.size() > 1 && s[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty() && std::isfinite(*out);
}

bool ParseBool(const YAML::Node& node, bool* out) {
  if (!node.IsScalar()) return false;
  std::string s = node.Scalar();
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (s == "true" || s == "yes" || s == "on") return *out = true, true;
  if (s == "false" || s == "no" || s == "off") return *out = false, true;
  return false;
}

std::string FormatReal(double value) {
  std::string s = fmt::format("{}", value);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace yaml_scalar

void ThrowTypeError(const YAML::Node& node, const std::string& path, const std::string& what) {
  throw ConfigError(yaml_scalar::Where(node) + path + ": expected " + what + ", got " +
                    yaml_scalar::Describe(node));
}

std::string JoinOptionNames(const std::vector<std::string>& names) { return Join(names, ", "); }

std::string SuggestOptionName(const std::string& word, const std::vector<std::string>& names) {
  return DidYouMean(word, names);
}

}  // namespace retarget
