#include "stages/fit/expression_track.h"

#include <fmt/format.h>

#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/yaml_document.h"
#include "stages/rig/rig.h"

namespace retarget {

ExpressionTrack::ExpressionTrack(const std::string& path,
                                 const std::vector<std::string>& expressions) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap() || !root["keys"] || !root["keys"].IsSequence() || root["keys"].size() == 0)
    throw ConfigError(path + ": expected keys: [{frame: 0, smile: 0.0}, ...]");
  for (const auto& item : root)
    if (item.first.Scalar() != "keys")
      throw ConfigError(path + ": " + item.first.Scalar() + ": unknown key");
  const YAML::Node keys = root["keys"];
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string where = fmt::format("{}: keys[{}]", path, i);
    if (!keys[i].IsMap()) throw ConfigError(where + ": expected {frame: N, name: weight, ...}");
    long long frame = -1;
    std::vector<std::pair<std::string, double>> named;
    for (const auto& item : keys[i]) {
      const std::string key = item.first.Scalar();
      if (key == "frame") {
        if (!yaml_scalar::ParseInt(item.second, &frame) || frame < 0)
          throw ConfigError(where + ".frame: expected a whole number from 0");
        continue;
      }
      double w = 0;
      if (!yaml_scalar::ParseReal(item.second, &w) || w < -1 || w > 2)
        throw ConfigError(where + "." + key + ": expected a weight from -1 to 2");
      named.emplace_back(key, w);
    }
    if (frame < 0) throw ConfigError(where + ": no frame");
    if (!keys_.empty() && frame <= keys_.back().first)
      throw ConfigError(where + ".frame: keys must be in increasing frame order");
    try {
      keys_.emplace_back(frame, CompleteWeights(named, expressions));
    } catch (const RunError& e) {
      throw ConfigError(where + ": " + e.what());
    }
  }
}

std::vector<double> ExpressionTrack::At(int64_t frame) const {
  if (frame <= keys_.front().first) return keys_.front().second;
  if (frame >= keys_.back().first) return keys_.back().second;
  size_t i = 1;
  while (keys_[i].first < frame) ++i;
  const auto& [f0, w0] = keys_[i - 1];
  const auto& [f1, w1] = keys_[i];
  const double t = double(frame - f0) / double(f1 - f0);
  std::vector<double> out(w0.size());
  for (size_t e = 0; e < out.size(); ++e) out[e] = (1 - t) * w0[e] + t * w1[e];
  return out;
}

}  // namespace retarget
