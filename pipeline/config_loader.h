// The stage configuration: sections of options structs, filled from defaults, then a YAML
// file (--config), then --set section.key=value overrides, in that order, and checked
// before any frame is decoded. Every error is a ConfigError naming where the value came
// from and the full key path.
#pragma once

#include <string>
#include <vector>

#include "pipeline/options.h"

namespace retarget {

class ConfigLoader {
 public:
  explicit ConfigLoader(std::vector<OptionSection> sections);

  // A YAML mapping of sections, e.g. "encode: {crf: 20}".
  void LoadFile(const std::string& path);
  void LoadText(const std::string& yaml, const std::string& origin);
  // "section.key=value"; value is read as YAML ("20", "true", "[1, 2]").
  void ApplySet(const std::string& assignment);
  // Every section's rules.
  void Check() const;

  // The configuration as YAML, one commented line per key (config/default.yaml is this for
  // the defaults).
  std::string Dump() const;

  const std::vector<OptionSection>& sections() const { return sections_; }

 private:
  const OptionSection& Section(const std::string& name, const std::string& origin) const;
  void LoadNode(const YAML::Node& root, const std::string& origin);

  std::vector<OptionSection> sections_;
};

}  // namespace retarget
