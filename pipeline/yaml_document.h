// Reading YAML documents from users' files, with the guards a parser of untrusted input
// needs: a size cap, a nesting cap (yaml-cpp recurses per level) and messages that name the
// file and line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace retarget {

struct YamlLimits {
  size_t max_bytes = 4 << 20;  // larger files are refused
  int max_depth = 64;          // deeper flow or block nesting is refused
};

// Parses `text`; ConfigError "<origin>: ..." on a syntax error or a limit.
YAML::Node ParseYaml(const std::string& text, const std::string& origin, YamlLimits limits = {});

// Reads and parses a file; ConfigError naming the file when it is missing or unreadable.
YAML::Node LoadYamlFile(const std::string& path, YamlLimits limits = {});

}  // namespace retarget
