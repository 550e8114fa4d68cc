#include "pipeline/config_loader.h"

#include <algorithm>

#include "base/error.h"
#include "base/text.h"
#include "base/yaml_document.h"

namespace retarget {

ConfigLoader::ConfigLoader(std::vector<OptionSection> sections) : sections_(std::move(sections)) {}

const OptionSection& ConfigLoader::Section(const std::string& name,
                                           const std::string& origin) const {
  std::vector<std::string> names;
  for (const auto& s : sections_) {
    if (s.name == name) return s;
    names.push_back(s.name);
  }
  throw ConfigError(origin + ": unknown section '" + name + "'" + DidYouMean(name, names) +
                    "; sections: " + Join(names, ", "));
}

void ConfigLoader::LoadNode(const YAML::Node& root, const std::string& origin) {
  if (!root || root.IsNull()) return;
  if (!root.IsMap())
    throw ConfigError(origin + ": expected a mapping of sections (decode:, encode:, ...)");
  for (const auto& item : root) {
    const std::string name = item.first.IsScalar() ? item.first.Scalar() : "?";
    const OptionSection& section = Section(name, origin);
    try {
      section.load(item.second);
    } catch (const ConfigError& e) {
      throw ConfigError(origin + ": " + e.what());
    }
  }
}

void ConfigLoader::LoadFile(const std::string& path) { LoadNode(LoadYamlFile(path), path); }

void ConfigLoader::LoadText(const std::string& yaml, const std::string& origin) {
  LoadNode(ParseYaml(yaml, origin), origin);
}

void ConfigLoader::ApplySet(const std::string& assignment) {
  const std::string origin = "--set " + assignment;
  const size_t eq = assignment.find('=');
  const size_t dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
    throw ConfigError(origin + ": expected section.key=value, e.g. --set encode.crf=20");
  const std::string section = assignment.substr(0, dot);
  const std::string key = assignment.substr(dot + 1, eq - dot - 1);
  const std::string value = assignment.substr(eq + 1);
  YAML::Node parsed = ParseYaml(value.empty() ? "~" : value, origin);
  YAML::Node node(YAML::NodeType::Map);
  // A scalar without its position: "line 1, column 1" says nothing about a --set value.
  node[key] = parsed.IsScalar() ? YAML::Node(parsed.Scalar()) : parsed;
  try {
    Section(section, origin).load(node);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    throw ConfigError(what.rfind(origin, 0) == 0 ? what : origin + ": " + what);
  }
}

void ConfigLoader::Check() const {
  for (const auto& s : sections_) s.check();
}

std::string ConfigLoader::Dump() const {
  std::string out =
      "# retarget stage configuration. Every key, with its default and what it does.\n"
      "# Use with --config FILE, or override single keys with --set section.key=value.\n";
  for (const auto& s : sections_) {
    out += "\n" + s.name + ":\n";
    const YAML::Node values = s.save();
    std::vector<std::string> lines;
    size_t width = 0;
    for (const auto& [key, comment] : s.keys) {
      YAML::Emitter emitter;
      emitter << YAML::Flow << values[key];
      lines.push_back("  " + key + ": " + emitter.c_str());
      width = std::max(width, lines.back().size());
    }
    for (size_t i = 0; i < lines.size(); ++i) {
      out +=
          lines[i] + std::string(width - lines[i].size() + 2, ' ') + "# " + s.keys[i].second + "\n";
    }
  }
  return out;
}

}  // namespace retarget
