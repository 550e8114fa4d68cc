#include "base/yaml_document.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/error.h"
#include "base/text.h"

namespace retarget {
namespace {

// The deepest nesting of flow collections ([ {) and of block indentation, scanning outside
// quoted scalars and comments. Conservative: it over-counts rather than under-counts.
int NestingDepth(const std::string& text) {
  int flow = 0, deepest = 0;
  bool line_start = true;
  int indent = 0;
  char quote = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      line_start = true, indent = 0;
      continue;
    }
    if (line_start) {
      if (c == ' ' || c == '-') {
        ++indent;
        continue;
      }
      line_start = false;
      deepest = std::max(deepest, indent / 2);
    }
    if (quote) {
      if (c == quote) quote = 0;
      continue;
    }
    if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++flow);
    } else if ((c == ']' || c == '}') && flow > 0) {
      --flow;
    }
  }
  return deepest;
}

}  // namespace

YAML::Node ParseYaml(const std::string& text, const std::string& origin, YamlLimits limits) {
  if (text.size() > limits.max_bytes)
    throw ConfigError(fmt::format("{}: too large for a configuration ({} bytes, at most {})",
                                  origin, text.size(), limits.max_bytes));
  if (NestingDepth(text) > limits.max_depth)
    throw ConfigError(fmt::format("{}: nested deeper than {} levels", origin, limits.max_depth));
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: line {}, column {}: {}", origin, e.mark.line + 1,
                                  e.mark.column + 1, e.msg));
  }
}

YAML::Node LoadYamlFile(const std::string& path, YamlLimits limits) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a file");
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > limits.max_bytes)
    throw ConfigError(
        fmt::format("{}: too large ({} bytes, at most {})", path, size, limits.max_bytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseYaml(buffer.str(), path, limits);
}

namespace yaml_scalar {

std::string Where(const YAML::Node& node) {
  if (!node.IsDefined()) return "";  // a missing key's node has no place (Mark would throw)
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

YamlReader::YamlReader(std::string origin) : origin_(std::move(origin)) {}

void YamlReader::Fail(const std::string& path, const std::string& why) const {
  Fail(YAML::Node(), path, why);
}

void YamlReader::Fail(const YAML::Node& at, const std::string& path, const std::string& why) const {
  throw ConfigError((origin_.empty() ? "" : origin_ + ": ") + yaml_scalar::Where(at) +
                    (path.empty() ? "" : path + ": ") + why);
}

void YamlReader::CheckKeys(const YAML::Node& map, const std::string& path,
                           const std::vector<std::string>& known) const {
  if (!map.IsMap()) Fail(map, path, "expected a mapping, got " + yaml_scalar::Describe(map));
  for (const auto& item : map) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : "?";
    if (std::find(known.begin(), known.end(), key) == known.end())
      Fail(item.first, path.empty() ? key : path + "." + key,
           "unknown key" + DidYouMean(key, known) + "; known keys: " + Join(known, ", "));
  }
}

std::string YamlReader::Text(const YAML::Node& node, const std::string& path) const {
  if (!node || !node.IsScalar() || node.Scalar().empty())
    Fail(node, path, "expected a text value, got " + yaml_scalar::Describe(node));
  return node.Scalar();
}

long long YamlReader::Int(const YAML::Node& node, const std::string& path, long long min,
                          long long max) const {
  long long v = 0;
  if (!node || !yaml_scalar::ParseInt(node, &v))
    Fail(node, path, "expected a whole number, got " + yaml_scalar::Describe(node));
  if (v < min || v > max) Fail(node, path, fmt::format("{} is out of range [{}, {}]", v, min, max));
  return v;
}

double YamlReader::Real(const YAML::Node& node, const std::string& path, double min,
                        double max) const {
  double v = 0;
  if (!node || !yaml_scalar::ParseReal(node, &v))
    Fail(node, path, "expected a number, got " + yaml_scalar::Describe(node));
  if (v < min || v > max) Fail(node, path, fmt::format("{} is out of range [{}, {}]", v, min, max));
  return v;
}

}  // namespace retarget
