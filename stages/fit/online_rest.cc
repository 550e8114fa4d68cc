#include "stages/fit/online_rest.h"

#include <algorithm>
#include <cmath>

namespace retarget {

OnlineRest::OnlineRest(std::vector<cv::Point3d> prior, std::vector<int> rigid, FaceLayout layout,
                       OnlineRestOptions options)
    : prior_(std::move(prior)),
      rigid_(std::move(rigid)),
      layout_(std::move(layout)),
      options_(options) {}

void OnlineRest::SetFrameRate(double fps) {
  frame_rate_ = fps > 0 && std::isfinite(fps) ? fps : 30.0;
}

int OnlineRest::FramesOf(double seconds) const {
  return std::max(1, static_cast<int>(std::lround(seconds * frame_rate_)));
}

bool OnlineRest::Add(int64_t frame, const Points& image) {
  if (CountKnown(image) == 0) return false;
  if (seen_++ % stride_ == 0) {
    frames_.push_back(frame);
    images_.push_back(image);
  }
  // Full: every other frame kept goes, and from now on every other one is sampled.
  if (static_cast<int>(frames_.size()) >= options_.sample_frames) {
    size_t kept = 0;
    for (size_t i = 0; i < frames_.size(); i += 2, ++kept) {
      if (kept == i) continue;  // (a vector moved onto itself empties)
      frames_[kept] = frames_[i];
      images_[kept] = std::move(images_[i]);
    }
    frames_.resize(kept);
    images_.resize(kept);
    stride_ *= 2;
  }
  if (!calibrated_ &&
      seen_ >= std::max<int64_t>(options_.calibration_frames, FramesOf(options_.calibration_s)))
    calibrated_ = true;
  const int refresh = FramesOf(calibrated_ ? options_.refresh_s : options_.calibrating_refresh_s);
  if (estimate_.empty() || ++since_estimate_ >= refresh) Estimate();
  if (estimate_.empty()) return false;
  EaseTowardEstimate();
  return true;
}

void OnlineRest::Estimate() {
  since_estimate_ = 0;
  PerformerNeutral next = EstimatePerformerNeutral(frames_, images_, prior_, rigid_, layout_);
  if (!next.empty()) estimate_ = std::move(next);
}

void OnlineRest::EaseTowardEstimate() {
  if (rest_.empty()) {
    rest_ = estimate_;
    return;
  }
  const double ease = calibrated_ ? options_.ease_s : options_.calibrating_ease_s;
  rest_ = EaseRest(rest_, estimate_, 1.0 / FramesOf(ease));
}

PerformerNeutral EaseRest(const PerformerNeutral& from, const PerformerNeutral& to, double share) {
  PerformerNeutral out = to;
  if (from.shape.size() != to.shape.size()) return out;
  for (size_t k = 0; k < to.shape.size(); ++k)
    if (IsKnown(from.shape[k]) && IsKnown(to.shape[k]))
      out.shape[k] = from.shape[k] + share * (to.shape[k] - from.shape[k]);
  if (from.shape3d.size() == to.shape3d.size())
    for (size_t k = 0; k < to.shape3d.size(); ++k)
      if (std::isfinite(from.shape3d[k].x) && std::isfinite(to.shape3d[k].x))
        out.shape3d[k] = from.shape3d[k] + share * (to.shape3d[k] - from.shape3d[k]);
  out.gaze = from.gaze;
  return out;
}

}  // namespace retarget
