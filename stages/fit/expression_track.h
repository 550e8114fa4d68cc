// Expression weights imposed from keyframes (SPEC section 2, the paper's Fig. 7):
//   keys: [{frame: 0, smile: 0.0}, {frame: 30, smile: 1.0}]
// linearly interpolated between keys and held beyond the ends. In each key, expressions not
// named get 0 except that the first one not named takes what the named ones leave of 1.
#pragma once

#include <string>
#include <vector>

namespace retarget {

class ExpressionTrack {
 public:
  // ConfigError naming the file and key.
  ExpressionTrack(const std::string& path, const std::vector<std::string>& expressions);
  std::vector<double> At(int64_t frame) const;

 private:
  std::vector<std::pair<int64_t, std::vector<double>>> keys_;
};

}  // namespace retarget
