// The whole stage configuration: one options struct per section, in pipeline order. This
// is the one table that names every section (config/default.yaml is its Dump()).
#pragma once

#include <string>
#include <vector>

#include "pipeline/config_loader.h"
#include "pipeline/runner.h"
#include "stages/composite/composite_stage.h"
#include "stages/decode/decode_stage.h"
#include "stages/encode/encode_stage.h"
#include "stages/fit/fit_stage.h"
#include "stages/synthesize/synthesize_stage.h"
#include "stages/track/track_stage.h"

namespace retarget {

struct Config {
  RunOptions run;
  DecodeOptions decode;
  TrackerOptions track;
  FitOptions fit;
  SynthesizeOptions synthesize;
  CompositeOptions composite;
  EncodeOptions encode;

  // The sections bound to this object's fields (valid while it lives).
  std::vector<OptionSection> Sections();
};

// Builds the configuration from defaults, `config_file` (if not empty) and `sets`, checked.
// ConfigError on any problem.
Config LoadConfig(const std::string& config_file, const std::vector<std::string>& sets);

// The configuration from YAML text (a plan's), over the defaults, checked; `origin` names it
// in errors.
Config LoadConfigText(const std::string& yaml, const std::string& origin);

// The effective configuration as YAML (what --print-config prints).
std::string ConfigYaml(Config config);

// The defaults as commented YAML (what config/default.yaml holds).
std::string DefaultConfigYaml();

}  // namespace retarget
