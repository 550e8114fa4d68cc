#include "stages/track/track_backfill.h"

#include <algorithm>

namespace retarget {

void TrackBackfill::Forget() {
  gap_.clear();
  bytes_ = 0;
}

void TrackBackfill::Keep(int64_t frame, const cv::Mat& image) {
  // The backward track cannot cross a frame without a picture.
  if (!gap_.empty() && gap_.back().frame + 1 != frame) Forget();
  if (image.empty()) {
    Forget();
    return;
  }
  cv::Mat gray = OwnedGrayImage(image);
  bytes_ += gray.total();
  gap_.push_back({frame, std::move(gray)});
  while (bytes_ > kept_bytes_ && !gap_.empty()) {
    bytes_ -= gap_.front().gray.total();
    gap_.pop_front();
  }
}

std::vector<BackfilledFace> TrackBackfill::Add(int64_t frame, const cv::Mat& image,
                                               const TrackResult& result,
                                               const FaceTracker& forward) {
  std::vector<BackfilledFace> reached;
  if (!result.found) {
    Keep(frame, image);
    return reached;
  }
  if (!gap_.empty() && gap_.back().frame + 1 == frame) {
    // The tracker as it stands on this face, run towards the past: the head turns away, or
    // hides, frame by frame, as the forward track follows it when it turns the other way.
    FaceTracker backward = forward;
    for (auto kept = gap_.rbegin(); kept != gap_.rend(); ++kept) {
      TrackResult r = backward.Track(kept->gray);
      if (!r.found) break;
      r.detected = false;
      reached.push_back({kept->frame, std::move(r)});
    }
    std::reverse(reached.begin(), reached.end());
    backfilled_ += static_cast<int64_t>(reached.size());
  }
  Forget();
  return reached;
}

}  // namespace retarget
