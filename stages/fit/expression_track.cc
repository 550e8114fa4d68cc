#include "stages/fit/expression_track.h"

#include <fmt/format.h>

#include <algorithm>

#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/text.h"
#include "pipeline/yaml_document.h"
#include "stages/rig/rig.h"

namespace retarget {

ExpressionTrack::ExpressionTrack(const std::string& path,
                                 const std::vector<std::string>& expressions,
                                 const std::vector<std::string>& regions) {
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
    std::vector<std::pair<std::string, double>> named;  // for every region
    std::vector<std::vector<std::pair<std::string, double>>> by_region(regions.size());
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
      const size_t dot = key.find('.');
      if (dot == std::string::npos) {
        named.emplace_back(key, w);
        continue;
      }
      const auto region = std::find(regions.begin(), regions.end(), key.substr(0, dot));
      if (region == regions.end())
        throw ConfigError(fmt::format("{}: '{}' is not a region of the rig ({})", where,
                                      key.substr(0, dot), Join(regions, ", ")));
      by_region[region - regions.begin()].emplace_back(key.substr(dot + 1), w);
    }
    if (frame < 0) throw ConfigError(where + ": no frame");
    if (!keys_.empty() && frame <= keys_.back().first)
      throw ConfigError(where + ".frame: keys must be in increasing frame order");
    std::vector<std::vector<double>> weights;
    for (const auto& own : by_region) {
      std::vector<std::pair<std::string, double>> region = own;
      for (const auto& [name, w] : named)
        if (std::none_of(own.begin(), own.end(), [&](const auto& o) { return o.first == name; }))
          region.emplace_back(name, w);
      try {
        weights.push_back(CompleteWeights(region, expressions));
      } catch (const RunError& e) {
        throw ConfigError(where + ": " + e.what());
      }
    }
    keys_.emplace_back(frame, std::move(weights));
  }
}

std::vector<std::vector<double>> ExpressionTrack::At(int64_t frame) const {
  if (frame <= keys_.front().first) return keys_.front().second;
  if (frame >= keys_.back().first) return keys_.back().second;
  size_t i = 1;
  while (keys_[i].first < frame) ++i;
  const auto& [f0, w0] = keys_[i - 1];
  const auto& [f1, w1] = keys_[i];
  const double t = double(frame - f0) / double(f1 - f0);
  std::vector<std::vector<double>> out = w0;
  for (size_t r = 0; r < out.size(); ++r)
    for (size_t e = 0; e < out[r].size(); ++e) out[r][e] = (1 - t) * w0[r][e] + t * w1[r][e];
  return out;
}

}  // namespace retarget
