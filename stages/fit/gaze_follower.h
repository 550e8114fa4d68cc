// The performer's gaze followed from frame to frame: steady while the eyes hold still, a
// glance followed at once, held while the lids cover the irises; and the gaze's rest (where
// the performer looks ahead), from the whole clip or learnt as the frames come.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace retarget {

// Readings at least this sure count toward the rest.
inline constexpr double kSureGaze = 0.5;

// The rest of a clip's gaze readings (FaceGaze): their median; NaN with too few.
cv::Point2d RestGaze(const std::vector<cv::Point2d>& readings);

class GazeFollower {
 public:
  // `rest` NaN: learnt from the frames as they come.
  explicit GazeFollower(cv::Point2d rest = {NAN, NAN}) : rest_(rest), rest_given_(IsSet(rest)) {}
  // A frame's reading (none: no iris seen) and its confidence; the gaze followed (held while
  // none is seen, none before the first).
  std::optional<cv::Point2d> Follow(const std::optional<cv::Point2d>& reading, double confidence);
  // Where the performer looks ahead (NaN until known).
  cv::Point2d rest() const { return rest_; }

 private:
  static bool IsSet(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y); }
  std::optional<cv::Point2d> followed_;
  cv::Point2d rest_;
  bool rest_given_;
  int seen_ = 0;
};

}  // namespace retarget
