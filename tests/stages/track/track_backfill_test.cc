// Following a face back into the frames before it was found, on the generated head that
// starts turned 60 degrees away (the frontal detector finds it only past about 45).
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>

#include "stages/track/face_tracker.h"
#include "stages/track/track_backfill.h"
#include "tests/testing/turning_head.h"

namespace retarget {

namespace {

// The inner points' (brows, eyes, nose, mouth) mean error under this share of the face box's
// diagonal: on the face (followed back to 60 degrees: at most 0.038; a track off the face:
// 0.1 and more). The jaw is left out: the generated head's truth there is the hidden 3-D
// jaw, where dlib marks the visible outline.
constexpr double kOnFaceInnerError = 0.05;
// Followed back to a head turned 75-85 degrees (past the detectors' reach): the predictor
// there is off by up to 0.1 (measured 0.07-0.098 at frames 0-4).
constexpr double kFarTurnedInnerError = 0.11;
constexpr int kFrames = 60;  // 60 degrees to the front in 15 frames, and back

double InnerError(const Points& got, const Points& truth) {
  std::vector<cv::Point2f> corners(truth.begin(), truth.end());
  const cv::Rect2f box = cv::boundingRect(corners);
  double sum = 0;
  for (size_t k = 17; k < truth.size(); ++k) sum += cv::norm(got[k] - truth[k]);
  return sum / double(truth.size() - 17) / std::hypot(box.width, box.height);
}

struct Run {
  std::map<int64_t, TrackResult> faces;  // the forward track's and the backfill's, by frame
  std::map<int64_t, Points> truths;      // each frame's true points, as it was drawn
  int first_found = -1;                  // the first frame the forward tracker found the face in
  // Faces in the frames before the forward tracker first found one: followed back.
  int FollowedBackAtStart() const {
    int n = 0;
    for (const auto& [frame, track] : faces) n += frame < first_found && track.found;
    return n;
  }
  bool in_order = true;  // each backfill's faces oldest first, and before their finder
};

// The clip through the forward tracker and the backfill, up to the frame where the face is
// first found (the backfill has then run); `blank` frames are given without a picture
// (undecodable).
Run TrackWithBackfill(const testing::TurningHead& clip, size_t kept_bytes, int blank = -1) {
  const static LandmarkDetector68 detector;
  FaceTracker tracker(detector, {});
  TrackBackfill backfill(kept_bytes);
  Run run;
  for (int t = 0; t < kFrames && run.first_found < 0; ++t) {
    Points truth;
    const cv::Mat frame = t == blank ? cv::Mat() : clip.Frame(t, &truth);
    run.truths[t] = truth;
    const TrackResult forward = frame.empty() ? TrackResult{} : tracker.Track(frame);
    if (forward.found && run.first_found < 0) run.first_found = t;
    if (forward.found) run.faces[t] = forward;
    int64_t last = -1;
    for (auto& face : backfill.Add(t, frame, forward, tracker)) {
      run.in_order = run.in_order && face.frame > last && face.frame < t;
      last = face.frame;
      run.faces[face.frame] = std::move(face.track);
    }
  }
  return run;
}

}  // namespace

TEST_CASE("A head that starts turned away is followed back from where it is first found",
          "[track][backfill]") {
  const testing::TurningHead clip("yaw=85", kFrames, false, true);
  const Run run = TrackWithBackfill(clip, TrackBackfill::kDefaultKeptBytes);
  REQUIRE(run.first_found > 0);  // the detectors miss the head turned past 75 degrees at first
  CHECK(run.FollowedBackAtStart() == run.first_found);
  CHECK(run.in_order);
  for (int frame = 0; frame < run.first_found; ++frame) {
    INFO("frame " << frame);
    REQUIRE(run.faces.at(frame).found);
    CHECK(InnerError(run.faces.at(frame).points, run.truths.at(frame)) < kFarTurnedInnerError);
  }
}

TEST_CASE(
    "The backfill reaches back only as far as the frames it keeps, and not across a "
    "frame without a picture",
    "[track][backfill]") {
  const testing::TurningHead clip("yaw=85", kFrames, false, true);
  const size_t frame_bytes = 1280 * 720;  // one grey frame
  SECTION("kept: the two frames before the face") {
    const Run run = TrackWithBackfill(clip, 2 * frame_bytes);
    REQUIRE(run.first_found > 2);
    CHECK(run.FollowedBackAtStart() == 2);
    CHECK(run.faces.count(run.first_found - 2) == 1);
    CHECK(run.faces.count(run.first_found - 3) == 0);
    CHECK(run.in_order);
  }
  SECTION("frame 1 undecodable: frames after it only") {
    const Run run = TrackWithBackfill(clip, TrackBackfill::kDefaultKeptBytes, 1);
    REQUIRE(run.first_found > 2);
    CHECK(run.FollowedBackAtStart() == run.first_found - 2);  // not frames 0 and 1
    CHECK(run.faces.count(0) == 0);
    CHECK(run.faces.count(2) == 1);
  }
}

}  // namespace retarget
