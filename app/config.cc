#include "app/config.h"

namespace retarget {

std::vector<OptionSection> Config::Sections() {
  return {BindSection(run),        BindSection(decode),    BindSection(track), BindSection(fit),
          BindSection(synthesize), BindSection(composite), BindSection(encode)};
}

Config LoadConfig(const std::string& config_file, const std::vector<std::string>& sets) {
  Config config;
  ConfigLoader loader(config.Sections());
  if (!config_file.empty()) loader.LoadFile(config_file);
  for (const auto& set : sets) loader.ApplySet(set);
  loader.Check();
  return config;
}

Config LoadConfigText(const std::string& yaml, const std::string& origin) {
  Config config;
  ConfigLoader loader(config.Sections());
  loader.LoadText(yaml, origin);
  loader.Check();
  return config;
}

std::string ConfigYaml(Config config) { return ConfigLoader(config.Sections()).Dump(); }

std::string DefaultConfigYaml() { return ConfigYaml(Config()); }

}  // namespace retarget
