#include "pipeline/yaml_document.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pipeline/error.h"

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

}  // namespace retarget
