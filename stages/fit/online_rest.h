// The performer's rest found as the frames come (fit.rest: online): causal, for a live input
// or a single pass over a file, where the whole clip is not there to look at first.
//
// - The frames' points are kept as an even sample of all seen so far: every frame at first,
//   every other one once the sample is full, then every fourth... Memory is bounded over any
//   length, and the rest comes from the whole past, not the last minutes.
// - The rest is estimated from that sample (EstimatePerformerNeutral) every few frames.
// - The rest the fit uses eases toward each new estimate, so the output never jumps: within
//   a quarter of a second while calibrating (the first second, or until enough frames are
//   seen), over a few seconds after.
#pragma once

#include <cstdint>
#include <vector>

#include "face/face_layout.h"
#include "face/points.h"
#include "stages/fit/expression_transfer.h"

namespace retarget {

struct OnlineRestOptions {
  int sample_frames = 240;                         // frames kept for the estimate (each 68 points)
  double calibration_s = 1.0;                      // the first second...
  int calibration_frames = 24;                     // ...and at least this many frames with a face
  double calibrating_ease_s = 0.25, ease_s = 3.0;  // time to take over a new estimate
  double calibrating_refresh_s = 0.1, refresh_s = 0.5;  // between two estimates
};

class OnlineRest {
 public:
  // `prior`: the subject's 3-D neutral (the estimate's start).
  OnlineRest(std::vector<cv::Point3d> prior, std::vector<int> rigid, FaceLayout layout,
             OnlineRestOptions options = {});
  // The stream's frames per second, which the options' seconds are counted in (0 or not
  // finite: 30).
  void SetFrameRate(double fps);

  // Takes a frame's tracked points (all of the rig's). True when the rest changed.
  bool Add(int64_t frame, const Points& image);
  // The rest the fit uses now; empty before the first frame whose pose can be fitted.
  const PerformerNeutral& rest() const { return rest_; }
  bool calibrated() const { return calibrated_; }
  int64_t frames_seen() const { return seen_; }
  int sample_size() const { return static_cast<int>(frames_.size()); }
  const std::vector<int64_t>& sample_frames() const { return frames_; }

 private:
  void Estimate();
  void EaseTowardEstimate();
  int FramesOf(double seconds) const;

  std::vector<cv::Point3d> prior_;
  std::vector<int> rigid_;
  FaceLayout layout_;
  double frame_rate_ = 30;
  OnlineRestOptions options_;
  std::vector<int64_t> frames_;  // the sample: frame numbers and points
  std::vector<Points> images_;
  int64_t stride_ = 1;  // a frame in this many is sampled
  int64_t seen_ = 0;    // frames added
  int64_t since_estimate_ = 0;
  bool calibrated_ = false;
  PerformerNeutral estimate_, rest_;
};

// The rest `from` moved toward `to` by `share` (0..1), point by point, in 2-D and 3-D; a
// point `from` does not know takes `to`'s. The rest frames and counts are `to`'s.
PerformerNeutral EaseRest(const PerformerNeutral& from, const PerformerNeutral& to, double share);

}  // namespace retarget
