// --plot: yaw, pitch, roll and the expression weights over time, as a picture drawn with
// OpenCV. Memory is bounded: at most kMaxSamples samples are kept, neighbours are merged
// (averaged) when it fills, whatever the clip's length.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "base/stream_info.h"
#include "pipeline/frame.h"

namespace retarget {

class PosePlot {
 public:
  static constexpr size_t kMaxSamples = 2048;
  explicit PosePlot(std::vector<std::string> expressions) : expressions_(std::move(expressions)) {}
  void Add(const Frame& frame, const StreamInfo& stream);
  cv::Mat Draw(cv::Size size = {1200, 640}) const;
  size_t samples() const { return samples_.size(); }

 private:
  struct Sample {
    double time_s = 0, yaw = 0, pitch = 0, roll = 0, face = 0;  // face: share of frames with one
    std::vector<double> weights;
    int merged = 1;
  };
  std::vector<std::string> expressions_;
  std::vector<Sample> samples_;
  int stride_ = 1, pending_ = 0;  // frames per sample once merging has begun
  Sample accumulating_;
};

}  // namespace retarget
