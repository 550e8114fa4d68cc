#include "stages/fit/expression_track.h"

#include <fmt/format.h>

#include <algorithm>

#include "base/error.h"
#include "base/text.h"
#include "base/yaml_document.h"
#include "stages/rig/rig.h"

namespace retarget {
namespace {

// A key's gaze, [along, across]: how far the irises move from where the subject looks ahead,
// in eye widths (along: toward the image's right, across: down).
cv::Point2d ReadGaze(const YamlReader& y, const YAML::Node& node, const std::string& where) {
  if (!node.IsSequence() || node.size() != 2)
    y.Fail(node, where, "expected [along, across], each in -0.5..0.5 of the eye's width");
  return {y.Real(node[0], where + "[0]", -0.5, 0.5), y.Real(node[1], where + "[1]", -0.5, 0.5)};
}

// One key, {frame: N, smile: 0.7, mouth.open: 1, gaze: [0.1, 0]}: its frame, [region]
// [expression] weights and gaze. A name without a region sets every region that does not
// name it itself.
ExpressionTrack::Key ReadKey(const YamlReader& y, const YAML::Node& key, const std::string& where,
                             const std::vector<std::string>& expressions,
                             const std::vector<std::string>& regions) {
  if (!key.IsMap()) y.Fail(key, where, "expected {frame: N, name: weight, ...}");
  if (!key["frame"]) y.Fail(key, where, "no frame");
  const int64_t frame = y.Int(key["frame"], where + ".frame", 0, INT64_MAX);
  std::optional<cv::Point2d> gaze;
  std::vector<std::pair<std::string, double>> named;  // for every region
  std::vector<std::vector<std::pair<std::string, double>>> by_region(regions.size());
  for (const auto& item : key) {
    const std::string name = item.first.Scalar();
    if (name == "frame") continue;
    if (name == "gaze") {
      gaze = ReadGaze(y, item.second, where + ".gaze");
      continue;
    }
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
  return {frame, weights, gaze};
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
    Key k = ReadKey(y, keys[i], where, expressions, regions);
    if (!keys_.empty() && k.frame <= keys_.back().frame)
      y.Fail(keys[i]["frame"], where + ".frame", "keys must be in increasing frame order");
    keys_.push_back(std::move(k));
  }
}

std::vector<std::vector<double>> ExpressionTrack::At(int64_t frame) const {
  if (frame <= keys_.front().frame) return keys_.front().weights;
  if (frame >= keys_.back().frame) return keys_.back().weights;
  size_t i = 1;
  while (keys_[i].frame < frame) ++i;
  const Key& a = keys_[i - 1];
  const Key& b = keys_[i];
  const double t = double(frame - a.frame) / double(b.frame - a.frame);
  std::vector<std::vector<double>> out = a.weights;
  for (size_t r = 0; r < out.size(); ++r)
    for (size_t e = 0; e < out[r].size(); ++e)
      out[r][e] = (1 - t) * a.weights[r][e] + t * b.weights[r][e];
  return out;
}

std::optional<cv::Point2d> ExpressionTrack::GazeAt(int64_t frame) const {
  // Between the keys that name a gaze, as the weights are between all keys.
  const Key* before = nullptr;
  for (const Key& k : keys_) {
    if (!k.gaze) continue;
    if (k.frame >= frame) {
      if (!before || k.frame == frame) return k.gaze;
      const double t = double(frame - before->frame) / double(k.frame - before->frame);
      return (1 - t) * *before->gaze + t * *k.gaze;
    }
    before = &k;
  }
  return before ? before->gaze : std::nullopt;
}

}  // namespace retarget
