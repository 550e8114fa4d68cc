// Expression weights imposed from keyframes (the paper's Fig. 7):
//   keys: [{frame: 0, smile: 0.0}, {frame: 30, smile: 1.0, mouth.open: 0.4, gaze: [0.1, 0]}]
// linearly interpolated between keys and held beyond the ends. A key names an expression for
// every region (smile) or for one (mouth.smile), which then wins there. In each region,
// expressions not named get 0 except that the first one not named takes what the named ones
// leave of 1. A key may give the gaze, [along, across]: how far the irises move from where
// the subject looks ahead, in eye widths; interpolated between the keys that give one, held
// beyond them.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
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
  // The gaze's shift at `frame`; none when no key gives one.
  std::optional<cv::Point2d> GazeAt(int64_t frame) const;

  struct Key {
    int64_t frame = 0;
    std::vector<std::vector<double>> weights;  // [region][expression]
    std::optional<cv::Point2d> gaze;
  };

 private:
  std::vector<Key> keys_;
};

}  // namespace retarget
