#include "stages/fit/gaze_follower.h"

#include <algorithm>
#include <cmath>

#include "base/statistics.h"

namespace retarget {
namespace {

// Frame-to-frame change of a still eye's reading (in eye widths): below, damped; a glance
// moves by 0.05-0.3 a frame and passes at once.
constexpr double kGazeNoise = 0.025;
// The pull toward the last frame's gaze of a still eye: a delay of about this many frames.
constexpr double kGazeSmoothing = 2.0;
// Readings less sure than this are not taken (the lids half over the iris, a faint eye).
constexpr double kMinConfidence = 0.3;
// Learnt online, the rest follows the confident readings over about this many frames.
constexpr double kRestFrames = 90;
constexpr size_t kMinRestReadings = 5;

}  // namespace

cv::Point2d RestGaze(const std::vector<cv::Point2d>& readings) {
  if (readings.size() < kMinRestReadings) return {NAN, NAN};
  std::vector<double> x, y;
  for (const auto& r : readings) x.push_back(r.x), y.push_back(r.y);
  return {Median(x), Median(y)};
}

std::optional<cv::Point2d> GazeFollower::Follow(const std::optional<cv::Point2d>& reading,
                                                double confidence) {
  if (!reading || confidence < kMinConfidence) return followed_;  // held
  ++seen_;
  if (!rest_given_)
    rest_ = IsSet(rest_) ? rest_ + (*reading - rest_) * (1.0 / std::min<double>(seen_, kRestFrames))
                         : *reading;
  if (!followed_) {
    followed_ = reading;
    return followed_;
  }
  const double speed = cv::norm(*reading - *followed_) / kGazeNoise;
  const double k = 1.0 / (1.0 + kGazeSmoothing / (1.0 + speed * speed));
  *followed_ += k * (*reading - *followed_);
  return followed_;
}

}  // namespace retarget
