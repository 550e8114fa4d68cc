// Expression weights imposed from keyframes (the paper's Fig. 7):
//   keys: [{frame: 0, smile: 0.0}, {frame: 30, smile: 1.0, mouth.open: 0.4}]
// linearly interpolated between keys and held beyond the ends. A key names an expression for
// every region (smile) or for one (mouth.smile), which then wins there. In each region,
// expressions not named get 0 except that the first one not named takes what the named ones
// leave of 1.
#pragma once

#include <string>
#include <vector>

namespace retarget {

class ExpressionTrack {
 public:
  // ConfigError naming the file and key.
  ExpressionTrack(const std::string& path, const std::vector<std::string>& expressions,
                  const std::vector<std::string>& regions = {"face"});
  // [region][expression]
  std::vector<std::vector<double>> At(int64_t frame) const;

 private:
  std::vector<std::pair<int64_t, std::vector<std::vector<double>>>> keys_;
};

}  // namespace retarget
