// An annotated face (a test photo, tests/testing/test_photos.h) moved along a smooth known path:
// frames and the true points of each, for tracking tests and benchmarks. Each frame is the photo
// under a similarity transform (drifting position, a slow turn of the image plane, a zoom) with
// fresh sensor noise, so a detector's per-frame jitter shows as it would on video.
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <string>

#include "stages/rig/pts_io.h"

namespace retarget::testing {

struct MovingFaceOptions {
  std::string photo = "astronaut.png";  // a test photo's name (test_photos.h)
  cv::Size size{1280, 720};
  double face_px = 260;      // face width in the frames
  double noise_sigma = 3.0;  // per-pixel Gaussian noise, 8-bit levels
  double fps = 30;
  unsigned seed = 1;
  cv::Point2d centre{0.5, 0.5};  // where the path is centred, as fractions of the frame
};

// The small clips of the job's tests: the shipped photo (their rigs are the generated one) at
// this size.
MovingFaceOptions SmallFaceClip(cv::Size size, double face_px);

class MovingFace {
 public:
  explicit MovingFace(MovingFaceOptions options = {});
  // Frame t (BGR) and its true points.
  cv::Mat Frame(int t, Points* truth) const;

 private:
  MovingFaceOptions options_;
  cv::Mat photo_;
  Points points_;
  cv::Point2d centre_;
  double scale_ = 1;
};

}  // namespace retarget::testing

namespace retarget::testing {

// Writes `frames` frames of a MovingFace as an H.264 MP4 (with a tone as audio when
// `audio`); frames in [gap_from, gap_to) show no face (a plain noisy background).
// `edit`, when given, changes frame t (BGR) before it is encoded.
void WriteMovingFaceClip(const std::string& path, const MovingFaceOptions& options, int frames,
                         bool audio = true, int gap_from = -1, int gap_to = -1,
                         const std::function<void(int t, cv::Mat& frame)>& edit = {});

}  // namespace retarget::testing
