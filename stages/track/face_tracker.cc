#include "stages/track/face_tracker.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "face/face_layout.h"
#include "stages/rig/factorization.h"
#include "stages/rig/mean_face.h"
#include "stages/track/point_fusion.h"
#include "stages/track/posed_start.h"

namespace retarget {

namespace {

const FaceLayout kLayout = Ibug68Layout();
constexpr int64_t kReacquireFrames = 60;  // after a loss, prefer the old place this long
// How far the predictor's rigid points may lie from the flow's, a share of the face's size:
// a predictor on a good seed stays within about 1%.
constexpr double kMaxRigidDisagreement = 0.03;
// After this many seeded predictions in a row that disagree so, a detection decides (at most
// every this many frames): the flow may be the one drifting, as on the skin of a head turning
// fast, and only an answer independent of the track tells which.
constexpr int kDisagreementsToDetect = 2;
// Apart by this much (several times the predictor's own wander), the two tell of faces in
// different places: the track slid, or the predictor's seed did. A detection decides at once,
// so that a track off its face is set right (or dropped) on its next prediction, not after
// two more.
constexpr double kSlidDisagreement = 0.06;
// Within these angles the detector and predictor are trusted to settle such a disagreement;
// further turned, their answer is worse than the flow's (the predictor was trained on faces
// mostly from the front).
constexpr double kSettlingYawDeg = 35, kSettlingPitchDeg = 25;
// Without a face, the frame is searched for one (a detection at two sizes and in the mirror,
// ~135 ms at 720p) on each of the first this many frames, then on one in kSearchEvery: a
// stretch without a face costs a fifth, and the whole-clip passes follow a face found so back
// into the frames between (track_backfill.h); a live track finds it at most that late.
constexpr int kEagerSearchFrames = 30;
constexpr int kSearchEvery = 5;
// Where flow and predictor part (see Fuse), how far the point moves toward the predictor:
// all the way while the head is turned little (the predictor follows a blink or a fast mouth
// that the flow lags), halfway once it is turned past where the predictor is reliable
// (trained mostly on faces from the front: seeded where the true points put the face, on the
// generated head held at yaw 0 it is 0.034 of the face's diagonal off, at 30 0.04, at 45
// 0.05-0.057, at 55 0.075-0.08, at 65 0.12-0.13), where
// flow and predictor are each off on either side, and taking one then the other jumps by the
// gap. Halfway, an answer the predictor keeps is reached within a few predictions and a
// one-off one moves the point half as far.
constexpr double kReliableYawDeg = 30, kUnreliableYawDeg = 45;
constexpr double kReliablePitchDeg = 20, kUnreliablePitchDeg = 30;
constexpr double kUnreliablePull = 0.5;

// The side of the known points' box (a point the flow lost is NaN, and would make it anything).
double FaceSize(const Points& p) {
  std::vector<cv::Point2f> f;
  for (const auto& q : p)
    if (IsKnown(q)) f.emplace_back(q);
  if (f.empty()) return 1.0;
  const cv::Rect2f box = cv::boundingRect(f);
  return std::max(1.0f, std::max(box.width, box.height));
}

// Whether the head, at these angles (the mean face's reading of the track's points), is turned
// little enough for a detection to settle a disagreement between flow and predictor.
bool DetectionSettles(const std::optional<HeadAngles>& angles) {
  return angles && std::abs(angles->yaw_deg) <= kSettlingYawDeg &&
         std::abs(angles->pitch_deg) <= kSettlingPitchDeg;
}

// kReliableYawDeg..kUnreliableYawDeg (and pitch) as 1..0 for the head's `angles` (1 when
// they are unknown).
double PredictorReliability(const std::optional<HeadAngles>& angles) {
  if (!angles) return 1;
  const auto ramp = [](double deg, double reliable, double unreliable) {
    return std::clamp((unreliable - std::abs(deg)) / (unreliable - reliable), 0.0, 1.0);
  };
  return std::min(ramp(angles->yaw_deg, kReliableYawDeg, kUnreliableYawDeg),
                  ramp(angles->pitch_deg, kReliablePitchDeg, kUnreliablePitchDeg));
}

double Overlap(const cv::Rect& a, const cv::Rect& b) {
  const double i = (a & b).area();
  return i / std::max(1.0, double(a.area() + b.area()) - i);
}

// How far the predictor's rigid points (temples, nose, eye corners: no expression moves them)
// lie from where the flow carried them: RMS, a share of the face's size; 0 when the flow
// holds too few of them to say.
double RigidDisagreement(const Points& predicted, const Points& flowed) {
  double sum = 0;
  int n = 0;
  for (int k : kIbug68RigidPoints) {
    if (!IsKnown(flowed[k])) continue;
    const cv::Point2d d = predicted[k] - flowed[k];
    sum += d.dot(d), ++n;
  }
  return n >= 6 ? std::sqrt(sum / n) / FaceSize(flowed) : 0.0;
}

}  // namespace

FaceTracker::FaceTracker(const LandmarkDetector68& detector, TrackerOptions options)
    : detector_(detector), options_(options) {}

double FaceTracker::ShapeError(const Points& points) const {
  // The mean 3-D face seen by the best scaled orthographic camera: RMS residual over face
  // size. Turned heads are explained by the camera, so only shapes no face makes score high
  // (real faces, turned or not: 0.04-0.07; a shape with swapped points: ~0.2).
  try {
    const OrthoCamera camera = FitOrthoCamera(Ibug68MeanFace(), points);
    double sum = 0;
    for (size_t k = 0; k < points.size(); ++k) {
      const cv::Point2d d = camera.Project(Ibug68MeanFace()[k]) - points[k];
      sum += d.dot(d);
    }
    return std::sqrt(sum / double(points.size())) / FaceSize(points);
  } catch (const RunError&) {
    return 1e9;
  }
}

bool FaceTracker::Initialise(const cv::Mat& gray, TrackResult* out) {
  std::vector<cv::Rect> boxes;
  if (!previous_.empty()) {
    // Re-detection near the track: a crop around it, scaled so the face is ~160 px.
    const cv::Rect around = BoxOf(previous_);
    const int margin = around.width;
    const cv::Rect crop = cv::Rect(around.x - margin, around.y - margin, around.width + 2 * margin,
                                   around.height + 2 * margin) &
                          cv::Rect(0, 0, gray.cols, gray.rows);
    if (!crop.empty()) {
      const int side = std::max(crop.width, crop.height);
      const int max_side = std::clamp(int(side * 160.0 / std::max(1, around.width)), 160, 2000);
      for (cv::Rect b : detector_.DetectFaces(gray(crop), max_side)) boxes.push_back(b + crop.tl());
    }
    // Keep the face that overlaps the track.
    std::sort(boxes.begin(), boxes.end(), [&](const cv::Rect& a, const cv::Rect& b) {
      return Overlap(a, around) > Overlap(b, around);
    });
    if (!boxes.empty() && Overlap(boxes.front(), around) < 0.2) boxes.clear();
  } else {
    boxes = detector_.DetectFaces(gray, options_.detect_max_side);
    if (boxes.empty() && std::max(gray.cols, gray.rows) > options_.detect_max_side)
      boxes = detector_.DetectFaces(gray, std::max(gray.cols, gray.rows));  // small faces
    SortByChoice(&boxes, gray.size());
  }
  out->detected = true;
  since_detection_ = 0;
  if (boxes.empty())
    return previous_.empty() && (StartInMirror(gray, out) || StartAtAnyPose(gray, out));
  out->points = detector_.Landmarks(gray, boxes.front());
  // Where the detector's box sits relative to the face's frame: the predictor was trained on
  // such boxes, so later seeds from points are made the same way. Learnt when a track starts,
  // and kept through its re-detections: the box is the person's, and one drawn round an open
  // mouth or a turned head would move every later seed with that moment's expression or pose.
  if (!previous_.empty()) return true;
  const FaceFrame f = FaceFrameOf(out->points);
  const cv::Rect& d = boxes.front();
  box_relation_ = {(d.x + d.width / 2.0 - f.centre.x) / f.size,
                   (d.y + d.height / 2.0 - f.centre.y) / f.size, double(d.width) / f.size};
  return true;
}

bool FaceTracker::SearchDue() const {
  const int64_t without_face = frame_ - last_seen_ - 1;  // frames since the last with a face
  return without_face < kEagerSearchFrames || without_face % kSearchEvery == 0;
}

// Faces in the order track.face chooses them; shortly after a loss, nearest where the track
// was: the same person, not whichever face is largest now.
void FaceTracker::SortByChoice(std::vector<cv::Rect>* boxes, cv::Size frame) const {
  const auto centre = [](const cv::Rect& r) {
    return cv::Point2d(r.x + r.width / 2.0, r.y + r.height / 2.0);
  };
  const bool recent = !last_box_.empty() && frame_ - last_seen_ <= kReacquireFrames;
  const auto key = [&](const cv::Rect& r) -> double {
    if (recent) return cv::norm(centre(r) - centre(last_box_));
    switch (options_.face) {
      case FaceChoice::kLargest:
        return -double(r.area());
      case FaceChoice::kCentre:
        return cv::norm(centre(r) - cv::Point2d(frame.width / 2.0, frame.height / 2.0));
      case FaceChoice::kLeftmost:
        return r.x;
      case FaceChoice::kRightmost:
        return -double(r.x + r.width);
    }
    return 0;
  };
  std::stable_sort(boxes->begin(), boxes->end(),
                   [&](const cv::Rect& a, const cv::Rect& b) { return key(a) < key(b); });
}

bool FaceTracker::StartInMirror(const cv::Mat& gray, TrackResult* out) const {
  const auto mirror = [&](const cv::Rect& r) {
    return cv::Rect(gray.cols - r.x - r.width, r.y, r.width, r.height);
  };
  cv::Mat mirrored;
  cv::flip(gray, mirrored, 1);
  std::vector<cv::Rect> boxes;
  for (const cv::Rect& r : detector_.DetectFaces(mirrored, options_.detect_max_side))
    boxes.push_back(mirror(r));
  if (boxes.empty()) return false;
  SortByChoice(&boxes, gray.size());
  // The predictor reads the face where the detector found it, as on any detection; the
  // box-to-face relation is not learnt from it (the seeds are made in the image itself).
  out->points = MirrorIbug68(detector_.Landmarks(mirrored, mirror(boxes.front())), gray.cols);
  return true;
}

bool FaceTracker::StartAtAnyPose(const cv::Mat& gray, TrackResult* out) const {
  const std::vector<CnnFace> faces = detector_.DetectAnyPose(gray);
  if (faces.empty()) return false;
  std::vector<cv::Rect> boxes;
  for (const CnnFace& f : faces) boxes.push_back(cv::Rect(f.box));
  SortByChoice(&boxes, gray.size());
  const auto chosen = std::find_if(faces.begin(), faces.end(),
                                   [&](const CnnFace& f) { return cv::Rect(f.box) == boxes[0]; });
  const std::optional<Points> points = detector_.LandmarksFromMarks(gray, *chosen, box_relation_);
  if (!points) return false;
  out->points = *points;
  return true;
}

cv::Rect FaceTracker::SeedBox(const Points& points) const {
  return SeedBoxOf(points, box_relation_);
}

void FaceTracker::Start(const cv::Mat& image, const Points& points) {
  previous_gray_ = OwnedGrayImage(image);
  previous_ = points;
  previous_angles_ = MeanFaceAngles(points);
  previous_irises_ = {};
  last_box_ = BoxOf(points);
  last_seen_ = frame_;
  since_detection_ = 0;
}

// The previous frame's points carried into `gray` by optical flow (NaN where it failed;
// empty when the face is too small to follow); `*held` counts the points it holds.
Points FaceTracker::Flow(const cv::Mat& gray, int* held) const {
  Points flowed;
  *held = 0;
  // Optical flow on a crop around the face (cheap pyramids), forward and back, scaled
  // down so that a large face is followed at flow_face_px: as precise in the frame's
  // pixels, at a fraction of the cost.
  const cv::Rect box = BoxOf(previous_);
  const double scale = std::min(1.0, double(options_.flow_face_px) / std::max(1, box.width));
  const int margin = box.width / 2 + int(options_.klt_window_px / scale);
  const cv::Rect crop =
      cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
      cv::Rect(0, 0, gray.cols, gray.rows);
  const cv::Size work(cvRound(crop.width * scale), cvRound(crop.height * scale));
  if (work.width > 2 * options_.klt_window_px && work.height > 2 * options_.klt_window_px) {
    cv::Mat from_image = previous_gray_(crop), to_image = gray(crop);
    if (scale < 1) {
      cv::resize(from_image, from_image, work, 0, 0, cv::INTER_LINEAR);
      cv::resize(to_image, to_image, work, 0, 0, cv::INTER_LINEAR);
    }
    // Pixel centres at integers in both frames: x_work = (x - crop.x + 0.5) scale - 0.5.
    auto to_work = [&](const cv::Point2d& p) {
      return cv::Point2f(float((p.x - crop.x + 0.5) * scale - 0.5),
                         float((p.y - crop.y + 0.5) * scale - 0.5));
    };
    std::vector<cv::Point2f> from, to, back;
    for (const auto& p : previous_) from.push_back(to_work(p));
    std::vector<uchar> ok1, ok2;
    std::vector<float> err;
    const cv::Size window(options_.klt_window_px, options_.klt_window_px);
    const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01);
    // Each image's pyramid built once for both directions (given plain images, OpenCV
    // builds both pyramids in each call); the same pyramids, so the same flow.
    std::vector<cv::Mat> from_pyramid, to_pyramid;
    const int levels =
        cv::buildOpticalFlowPyramid(from_image, from_pyramid, window, options_.klt_levels, false);
    cv::buildOpticalFlowPyramid(to_image, to_pyramid, window, options_.klt_levels, false);
    cv::calcOpticalFlowPyrLK(from_pyramid, to_pyramid, from, to, ok1, err, window, levels, stop);
    cv::calcOpticalFlowPyrLK(to_pyramid, from_pyramid, to, back, ok2, err, window, levels, stop);
    flowed.assign(previous_.size(), cv::Point2d(NAN, NAN));
    for (size_t k = 0; k < from.size(); ++k) {
      if (ok1[k] && ok2[k] && cv::norm(back[k] - from[k]) < options_.flow_check_px * scale) {
        flowed[k] = cv::Point2d((double(to[k].x) + 0.5) / scale - 0.5 + crop.x,
                                (double(to[k].y) + 0.5) / scale - 0.5 + crop.y);
        ++*held;
      }
    }
  }
  return flowed;
}

// A detection around the track (marked in `out`): its face's points, none when it finds no face.
Points FaceTracker::DetectNearTrack(const cv::Mat& gray, TrackResult* out) {
  TrackResult probe;
  out->detected = true;
  return Initialise(gray, &probe) ? probe.points : Points();
}

// While tracking: this frame's predicted points. A detection when one is due; between
// predictions, where it holds, the flow; else the predictor on a seed the flow moved
// (`*seeded`).
Points FaceTracker::Predict(const cv::Mat& gray, const Points& flowed, int flow_ok,
                            TrackResult* out, bool* seeded) {
  Points predicted;
  if (since_detection_ >= options_.redetect_every ||
      (disagreeing_ >= kDisagreementsToDetect && since_detection_ >= kDisagreementsToDetect &&
       DetectionSettles(previous_angles_))) {
    // A detection near the track corrects the predictor's seed: every redetect_every frames,
    // and when the predictor keeps disagreeing with the flow. Missing it is no loss by
    // itself: the detector misses faces that are partly out of frame or turned, which the
    // flow and the shape check still follow; a face that is really gone fails those.
    predicted = DetectNearTrack(gray, out);
  }
  // Between predictions the flow alone carries the points, where it holds for nearly all.
  const bool flow_holds = flow_ok >= int(previous_.size()) * 9 / 10;
  if (predicted.empty() && flow_holds && options_.predict_every > 1 &&
      frame_ % options_.predict_every != 0) {
    predicted = flowed;
    for (size_t k = 0; k < predicted.size(); ++k)
      if (!IsKnown(predicted[k])) predicted[k] = previous_[k];
  }
  if (!previous_.empty() && predicted.empty()) {
    // Seed the predictor with where the flow says the face is now.
    Points seed = previous_;
    if (flow_ok > int(previous_.size()) / 2) {
      cv::Point2d shift(0, 0);
      int n = 0;
      for (size_t k = 0; k < seed.size(); ++k)
        if (IsKnown(flowed[k])) shift += flowed[k] - previous_[k], ++n;
      shift *= 1.0 / n;
      for (auto& p : seed) p += shift;
    }
    predicted = detector_.Landmarks(gray, SeedBox(seed));
    *seeded = true;
  }
  return predicted;
}

// The two readings joined (point_fusion.h), parted points taken toward the predictor all the
// way while it is reliable at the head's pose.
Points FaceTracker::Fuse(const cv::Mat& gray, const Points& predicted, const Points& flowed) const {
  FusionOptions fusion;
  fusion.agree_frac = options_.agree_frac;
  fusion.pull = options_.detector_pull;
  const double reliability = PredictorReliability(previous_angles_);
  fusion.apart_pull = kUnreliablePull + (1 - kUnreliablePull) * reliability;
  fusion.corner_carry = reliability;
  // The irises are looked for only where the corners may be carried (two more searches a
  // frame).
  return FusePoints(previous_, predicted, flowed, FaceSize(predicted), fusion,
                    fusion.corner_carry > 0 ? IrisesMoved(gray, flowed) : kIrisesUnseen);
}

// How each eye's iris moved from the last frame: found there and, now, inside the eye's
// contour as the flow carried it (NaN where either is missing).
IrisMotion FaceTracker::IrisesMoved(const cv::Mat& gray, const Points& flowed) const {
  IrisMotion moved = kIrisesUnseen;
  if (flowed.size() != previous_.size()) return moved;
  for (int e = 0; e < 2; ++e) {
    if (!previous_irises_[e].found()) continue;
    const Iris now = LocateIris(gray, PickPoints(flowed, kLayout.eyes[e]));
    if (now.found()) moved[e] = now.centre - previous_irises_[e].centre;
  }
  return moved;
}

TrackResult FaceTracker::Track(const cv::Mat& image) {
  TrackResult out;
  const cv::Mat gray = OwnedGrayImage(image);
  ++frame_;
  ++since_detection_;
  const bool tracking = !previous_.empty();
  Points predicted;  // the predictor's points this frame
  Points flowed;     // the previous points moved by optical flow (NaN where it failed)
  int flow_ok = 0;
  bool seeded = false;  // `predicted` comes from a seed made of the track's own points

  if (tracking) {
    flowed = Flow(gray, &flow_ok);
    predicted = Predict(gray, flowed, flow_ok, &out, &seeded);
  }
  if (previous_.empty()) {
    if (!SearchDue() || !Initialise(gray, &out)) {
      previous_gray_ = gray;
      return out;  // no face
    }
    predicted = out.points;
    flowed.clear();
  }

  // A prediction seeded from the track whose rigid points leave the flow's answers with a
  // face of another size or shape than the image shows; fed back as the next seed, frame
  // after frame, that shrinks (or squashes) the track away from the face while every shape
  // still looks like one. Then the flow carries the points this frame. (A detection is
  // independent of the track: it corrects the flow's drift.) Far apart, one of them slid:
  // a detection decides now.
  const double apart = seeded ? RigidDisagreement(predicted, flowed) : 0.0;
  if (apart > kSlidDisagreement && DetectionSettles(previous_angles_))
    if (Points found = DetectNearTrack(gray, &out); !found.empty())
      predicted = std::move(found), seeded = false;
  const bool disagree = seeded && apart > kMaxRigidDisagreement;
  if (seeded || out.detected) disagreeing_ = disagree ? disagreeing_ + 1 : 0;
  if (disagree)
    for (size_t k = 0; k < predicted.size(); ++k)
      if (IsKnown(flowed[k])) predicted[k] = flowed[k];
  const Points fused = Fuse(gray, predicted, flowed);
  const double shape_error = ShapeError(fused);
  const bool flow_failed = tracking && !flowed.empty() && flow_ok < int(fused.size()) / 3;
  if (shape_error > options_.max_shape_error || (flow_failed && !out.detected)) {
    previous_.clear();
    previous_angles_.reset();
    previous_irises_ = {};
    previous_gray_ = gray;
    out.found = false;
    return out;
  }
  out.found = true;
  out.points = fused;
  if (const auto pose = FitMeanFace(fused)) out.trust = pose->trust, out.angles = pose->angles;
  for (int e = 0; e < 2; ++e) out.irises[e] = LocateIris(gray, PickPoints(fused, kLayout.eyes[e]));
  previous_angles_ = out.angles;
  previous_irises_ = out.irises;
  last_box_ = BoxOf(fused);
  last_seen_ = frame_;
  const double flow_share = flowed.empty() ? 1.0 : double(flow_ok) / double(fused.size());
  out.confidence =
      std::clamp(1.0 - shape_error / options_.max_shape_error, 0.0, 1.0) * (0.5 + 0.5 * flow_share);
  previous_ = fused;
  previous_gray_ = gray;
  return out;
}

}  // namespace retarget
