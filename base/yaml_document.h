// Reading YAML documents from users' files, with the guards a parser of untrusted input
// needs: a size cap, a nesting cap (yaml-cpp recurses per level) and messages that name the
// file and line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <vector>

namespace retarget {

struct YamlLimits {
  size_t max_bytes = 4 << 20;  // larger files are refused
  int max_depth = 64;          // deeper flow or block nesting is refused
};

// Parses `text`; ConfigError "<origin>: ..." on a syntax error or a limit.
YAML::Node ParseYaml(const std::string& text, const std::string& origin, YamlLimits limits = {});

// Reads and parses a file; ConfigError naming the file when it is missing or unreadable.
YAML::Node LoadYamlFile(const std::string& path, YamlLimits limits = {});

// Parsing of YAML scalars, strict: the whole text must be the value.
namespace yaml_scalar {
// "line 3, column 7: " for nodes read from a document, "" for built nodes.
std::string Where(const YAML::Node& node);
// The scalar's text for messages ("nothing" for null, "a list"/"a mapping" for others).
std::string Describe(const YAML::Node& node);
bool ParseInt(const YAML::Node& node, long long* out);
bool ParseReal(const YAML::Node& node, double* out);
bool ParseBool(const YAML::Node& node, bool* out);
std::string FormatReal(double value);
}  // namespace yaml_scalar

// Throws ConfigError "<where><path>: expected <what>, got <found>".
[[noreturn]] void ThrowTypeError(const YAML::Node& node, const std::string& path,
                                 const std::string& what);

// The one reader of users' YAML documents (the configuration, rig.yaml, expression tracks):
// every message reads "<origin>: line L, column C: <key path>: <what is wrong>", the
// position when the document has one, an unknown key with its nearest known one and the list.
class YamlReader {
 public:
  // `origin`: the file, or "" when the caller adds it (the configuration's sections).
  explicit YamlReader(std::string origin = "");

  [[noreturn]] void Fail(const std::string& path, const std::string& why) const;
  [[noreturn]] void Fail(const YAML::Node& at, const std::string& path,
                         const std::string& why) const;
  // `map` must be a mapping whose keys are all `known`. `path` is its own ("" at the top).
  void CheckKeys(const YAML::Node& map, const std::string& path,
                 const std::vector<std::string>& known) const;
  std::string Text(const YAML::Node& node, const std::string& path) const;
  long long Int(const YAML::Node& node, const std::string& path, long long min,
                long long max) const;
  double Real(const YAML::Node& node, const std::string& path, double min = -HUGE_VAL,
              double max = HUGE_VAL) const;
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
};

}  // namespace retarget
