// A steady face tracker: dlib's detector and 68-point predictor fused with pyramidal
// Lucas-Kanade optical flow.
//
// - Detection (HOG) runs only to (re)initialise: on the first frames, after a loss, and every
//   redetect_every frames; while a face is tracked it runs in a crop around it, so it is
//   cheap, finds small faces and cannot jump to another person.
// - Every frame: the predictor, seeded from where the previous points' eyes and nose put the
//   face, and optical flow of the previous points (forward-backward checked). Where both
//   agree, the flow position pulled a little toward the predictor's (no jitter, no drift);
//   where they disagree, the predictor (halfway, once the head is turned past where the
//   predictor is reliable); where the predictor's rigid points leave the flow's,
//   the flow, and after two such frames a detection decides (while the head is turned little
//   enough for it to); at once when they are so far apart that the track (or the seed) slid.
//   A point no expression moves that the predictor alone moves away from the others (an eye
//   corner dragged by the iris) is fused as if the two agreed (point_fusion.h).
// - Each point's trust, from the head's pose (the mean face fitted to the points): lowered as
//   a jaw point's surface turns toward the outline, hidden behind it. (The flow's and the
//   predictor's agreement is no measure of it: they part most where the mouth moves fast.)
// - The detector reaches further turned one way than the other (on the generated head: 55
//   degrees of yaw one way, under 45 the other), so where it finds no face, it looks in the
//   mirror image, and the predictor reads the face there (mirrored back).
// - Without a face, every frame is searched for one for a second, then one frame in five
//   (searching costs several times tracking).
// - Loss: no face found, most flow failing, or a shape implausible for a face.
// - Several faces: track.face (largest by default) at the start, then the one overlapping the
//   track; after a loss, for two seconds, the one nearest where the track was.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <vector>

#include "face/face_results.h"
#include "stages/track/landmark_detector.h"
#include "stages/track/point_fusion.h"
#include "stages/track/posed_start.h"

namespace retarget {

enum class FaceChoice { kLargest, kCentre, kLeftmost, kRightmost };

struct TrackerOptions {
  int redetect_every = 30;       // frames between detections while tracking
  int predict_every = 2;         // frames between landmark predictions while the flow holds
  int detect_max_side = 640;     // the frame is scaled down to this for a full detection
  int klt_window_px = 21;        // optical flow window
  int klt_levels = 3;            // optical flow pyramid levels
  int flow_face_px = 160;        // larger faces: optical flow on a copy scaled to this width
  double flow_check_px = 1.0;    // forward-backward error above which a point's flow fails
  double detector_pull = 0.2;    // share of the way to the predictor's point, per frame
  double agree_frac = 0.04;      // flow and predictor agree within this share of face size
  double max_shape_error = 0.2;  // plausibility: shape error, as a share of face size
  FaceChoice face = FaceChoice::kLargest;  // which face when several start the track
  LostPolicy on_lost = LostPolicy::kHold;  // the pipeline's policy for frames without a face
};

// A copy carries the whole state of the track: it goes on from the same frame, points and
// learnt seeding (track_backfill.h runs one backwards in time).
class FaceTracker {
 public:
  FaceTracker(const LandmarkDetector68& detector, TrackerOptions options);
  // Call once per frame, in order (8-bit BGR or grey).
  TrackResult Track(const cv::Mat& image);
  // Starts the track from known points in `image` (an annotated or corrected frame): the next
  // Track() follows them without a detection.
  void Start(const cv::Mat& image, const Points& points);

 private:
  bool Initialise(const cv::Mat& gray, TrackResult* out);
  Points DetectNearTrack(const cv::Mat& gray, TrackResult* out);
  void SortByChoice(std::vector<cv::Rect>* boxes, cv::Size frame) const;  // first: to start on
  bool StartInMirror(const cv::Mat& gray, TrackResult* out) const;
  bool StartAtAnyPose(const cv::Mat& gray, TrackResult* out) const;
  bool SearchDue() const;  // whether a frame without a face is searched for one
  double ShapeError(const Points& points) const;
  cv::Rect SeedBox(const Points& points) const;  // the predictor's box for these points
  Points Flow(const cv::Mat& gray, int* held) const;
  Points Predict(const cv::Mat& gray, const Points& flowed, int flow_ok, TrackResult* out,
                 bool* seeded);
  Points Fuse(const cv::Mat& gray, const Points& predicted, const Points& flowed) const;
  IrisMotion IrisesMoved(const cv::Mat& gray, const Points& flowed) const;

  const LandmarkDetector68& detector_;
  TrackerOptions options_;
  cv::Mat previous_gray_;
  Points previous_;                            // last frame's points, empty when lost
  std::optional<HeadAngles> previous_angles_;  // and the head's angles the mean face reads
  std::array<Iris, 2> previous_irises_;        // and its irises
  int64_t frame_ = 0, since_detection_ = 0;
  int disagreeing_ = 0;    // seeded predictions in a row that the flow's rigid points disagree with
  cv::Rect last_box_;      // where the face was last seen
  int64_t last_seen_ = 0;  // and when (frames since then, less one: frames without a face)
  // The detector's box relative to the face's frame (centre offset x, y and side, in units of
  // the frame's size), learnt where a track starts; until then, as on real photos.
  cv::Vec3d box_relation_ = kPhotoBoxRelation;
};

}  // namespace retarget
