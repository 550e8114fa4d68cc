// One video frame on its way through the pipeline, with what each stage found for it.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

struct AVFrame;  // libav's

namespace retarget {

// What became of a frame (SPEC section 5).
enum class FrameStatus {
  kOk,            // the face was found and replaced
  kHeld,          // no face found: the last good pose was held
  kInterpolated,  // no face found: pose interpolated between good frames
  kPassthrough,   // frame copied unchanged
};
const char* ToString(FrameStatus status);

// What the face stages found for a frame: plain data, filled in pipeline order.
struct FaceTrackData {  // Slot::kTrack
  bool found = false;
  std::vector<cv::Point2d> points;  // the rig's N points (NaN unknown)
  double confidence = 0;
};
struct FaceFitData {  // Slot::kFit
  bool ok = false;
  bool fell_back = false;           // the fit failed; the last good solution is used
  std::vector<cv::Point2d> points;  // the subject's N points in the frame
  std::vector<double> weights;      // per rig expression
  double residual_px = 0;
  bool extrapolating = false;  // a weight or pose beyond what the rig's photos span
};
struct FaceOrientationData {  // Slot::kOrientation
  bool ok = false;
  cv::Matx33d rotation = cv::Matx33d::eye();
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  std::vector<double> depth;  // camera-space z per point
};
struct FaceImageData {  // Slot::kFace
  cv::Rect roi;
  cv::Mat bgr, mask;
  int drawn = 0, culled = 0;
  std::vector<std::pair<int, double>> sources;  // rig photo, weight
};

struct Frame {
  int64_t index = 0;  // 0-based, in decode order of presentation
  cv::Mat image;      // 8-bit BGR, upright
  // The decoded picture `image` was converted from as it is (not turned or resized), when
  // there is one: the encoder takes its pixels unchanged outside `changed`, which spares
  // converting the whole frame back and the rounding of a round trip. A stage that draws
  // into `image` adds what it drew to `changed`.
  std::shared_ptr<const AVFrame> source;
  cv::Rect changed;
  int64_t pts = 0;       // presentation time in StreamInfo::time_base
  int64_t duration = 0;  // in StreamInfo::time_base, 0 when unknown
  bool corrupt = false;  // the decoder reported damage (concealed or repeated frame)
  FrameStatus status = FrameStatus::kPassthrough;

  FaceTrackData track;
  FaceFitData fit;
  FaceOrientationData orientation;
  FaceImageData face;
  cv::Mat original;  // the reference frame before compositing (only for --debug-video)

  // Milliseconds each stage spent on this frame, in pipeline order.
  std::vector<std::pair<std::string, double>> stage_ms;
};

}  // namespace retarget
