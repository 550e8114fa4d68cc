#include "stages/fit/expression_track.h"

#include <fmt/format.h>

#include <algorithm>

#include "base/error.h"
#include "base/text.h"
#include "base/yaml_document.h"
#include "stages/rig/rig.h"

namespace retarget {
namespace {

// One key, {frame: N, smile: 0.7, mouth.open: 1}: its frame and [region][expression] weights.
// A name without a region sets every region that does not name it itself.
std::pair<int64_t, std::vector<std::vector<double>>> ReadKey(
    const YamlReader& y, const YAML::Node& key, const std::string& where,
    const std::vector<std::string>& expressions, const std::vector<std::string>& regions) {
  if (!key.IsMap()) y.Fail(key, where, "expected {frame: N, name: weight, ...}");
  if (!key["frame"]) y.Fail(key, where, "no frame");
  const int64_t frame = y.Int(key["frame"], where + ".frame", 0, INT64_MAX);
  std::vector<std::pair<std::string, double>> named;  // for every region
  std::vector<std::vector<std::pair<std::string, double>>> by_region(regions.size());
  for (const auto& item : key) {
    const std::string name = item.first.Scalar();
    if (name == "frame") continue;
    const double w = y.Real(item.second, where + "." + name, -1, 2);
    const size_t dot = name.find('.');
    if (dot == std::string::npos) {
      named.emplace_back(name, w);
      continue;
    }
    const auto region = std::find(regions.begin(), regions.end(), name.substr(0, dot));
    if (region == regions.end())
      y.Fail(item.first, where + "." + name,
             fmt::format("'{}' is not a region of the rig ({}){}", name.substr(0, dot),
                         Join(regions, ", "), DidYouMean(name.substr(0, dot), regions)));
    by_region[region - regions.begin()].emplace_back(name.substr(dot + 1), w);
  }
  std::vector<std::vector<double>> weights;
  for (const auto& own : by_region) {
    std::vector<std::pair<std::string, double>> region = own;
    // (An element, not a structured binding: clang 14 cannot capture one in a lambda.)
    for (const auto& expression : named)
      if (std::none_of(own.begin(), own.end(),
                       [&](const auto& o) { return o.first == expression.first; }))
        region.push_back(expression);
    try {
      weights.push_back(CompleteWeights(region, expressions));
    } catch (const RunError& e) {
      y.Fail(key, where, e.what());
    }
  }
  return {frame, weights};
}

}  // namespace

ExpressionTrack::ExpressionTrack(const std::string& path,
                                 const std::vector<std::string>& expressions,
                                 const std::vector<std::string>& regions) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlReader y(path);
  if (root.IsMap()) y.CheckKeys(root, "", {"keys"});
  if (!root.IsMap() || !root["keys"] || !root["keys"].IsSequence() || root["keys"].size() == 0)
    y.Fail(root, "", "expected keys: [{frame: 0, smile: 0.0}, ...]");
  const YAML::Node keys = root["keys"];
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string where = fmt::format("keys[{}]", i);
    const auto [frame, weights] = ReadKey(y, keys[i], where, expressions, regions);
    if (!keys_.empty() && frame <= keys_.back().first)
      y.Fail(keys[i]["frame"], where + ".frame", "keys must be in increasing frame order");
    keys_.emplace_back(frame, weights);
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
