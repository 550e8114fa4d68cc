// One video frame on its way through the pipeline, with what each stage found for it.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace retarget {

// What became of a frame (SPEC section 5).
enum class FrameStatus {
  kOk,            // the face was found and replaced
  kHeld,          // no face found: the last good pose was held
  kInterpolated,  // no face found: pose interpolated between good frames
  kPassthrough,   // frame copied unchanged
};
const char* ToString(FrameStatus status);

struct Frame {
  int64_t index = 0;     // 0-based, in decode order of presentation
  cv::Mat image;         // 8-bit BGR, upright
  int64_t pts = 0;       // presentation time in StreamInfo::time_base
  int64_t duration = 0;  // in StreamInfo::time_base, 0 when unknown
  bool corrupt = false;  // the decoder reported damage (concealed or repeated frame)
  FrameStatus status = FrameStatus::kPassthrough;

  // Milliseconds each stage spent on this frame, in pipeline order.
  std::vector<std::pair<std::string, double>> stage_ms;
};

}  // namespace retarget
