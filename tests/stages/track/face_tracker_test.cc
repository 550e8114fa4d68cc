// The tracker on a real annotated face moved along a known path (MovingFace), beside plain
// dlib (detector and predictor on every frame) on the same frames.
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "stages/track/face_tracker.h"
#include "tests/testing/moving_face.h"

namespace retarget {

namespace {

double MeanError(const Points& got, const Points& truth) {
  double sum = 0;
  for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(got[k] - truth[k]);
  return sum / static_cast<double>(truth.size());
}

}  // namespace

TEST_CASE("Tracking is as accurate as plain dlib and much steadier", "[track][tracker]") {
  const LandmarkDetector68 detector;
  const testing::MovingFace clip;
  FaceTracker tracker(detector, {});
  double ours = 0, plain = 0, ours_jitter = 0, plain_jitter = 0;
  Points ours_prev_err, plain_prev_err;
  const int frames = 60;
  for (int t = 0; t < frames; ++t) {
    Points truth;
    const cv::Mat frame = clip.Frame(t, &truth);
    const TrackResult r = tracker.Track(frame);
    REQUIRE(r.found);
    CHECK(r.confidence > 0.3);
    const auto boxes = detector.DetectFaces(frame, 640);
    REQUIRE_FALSE(boxes.empty());
    const Points p = detector.Landmarks(frame, boxes.front());
    ours += MeanError(r.points, truth);
    plain += MeanError(p, truth);
    Points oe, pe;
    for (size_t k = 0; k < truth.size(); ++k)
      oe.push_back(r.points[k] - truth[k]), pe.push_back(p[k] - truth[k]);
    if (t > 0) {
      ours_jitter += MeanError(oe, ours_prev_err);
      plain_jitter += MeanError(pe, plain_prev_err);
    }
    ours_prev_err = oe, plain_prev_err = pe;
  }
  INFO("error ours " << ours / frames << " px, plain " << plain / frames << " px; jitter ours "
                     << ours_jitter / frames << ", plain " << plain_jitter / frames);
  CHECK(ours <= 1.1 * plain);              // no worse than plain dlib
  CHECK(ours_jitter * 3 <= plain_jitter);  // at least three times steadier
}

TEST_CASE("A face that leaves is lost, and found again when it returns", "[track][tracker]") {
  const LandmarkDetector68 detector;
  const testing::MovingFace clip;
  FaceTracker tracker(detector, {});
  cv::Mat empty(720, 1280, CV_8UC3);
  cv::randu(empty, 60, 120);
  int found_before = 0, found_during = 0, found_after = 0;
  for (int t = 0; t < 45; ++t) {
    const bool away = t >= 15 && t < 30;
    const cv::Mat frame = away ? empty : clip.Frame(t, nullptr);
    const TrackResult r = tracker.Track(frame);
    (t < 15 ? found_before : away ? found_during : found_after) += r.found;
  }
  CHECK(found_before == 15);
  CHECK(found_during == 0);
  CHECK(found_after == 15);
  // No face at all: never found, never a crash.
  FaceTracker blank(detector, {});
  for (int t = 0; t < 3; ++t) CHECK_FALSE(blank.Track(empty).found);
}

}  // namespace retarget
