#include "stages/track/track_stage.h"

#include <fmt/format.h>

#include "base/error.h"
#include "base/text.h"
#include "stages/track/cnn_face_detector.h"

namespace retarget {

const OptionTable<TrackerOptions>& TableOf(const TrackerOptions&) {
  static const auto table =
      OptionTable<TrackerOptions>("track")
          .Int("redetect_every", &TrackerOptions::redetect_every, 1, 10000,
               "frames between face detections while a face is tracked")
          .Int("predict_every", &TrackerOptions::predict_every, 1, 10,
               "frames between landmark predictions while the optical flow holds (the flow "
               "carries the points between them)")
          .Int("detect_max_side", &TrackerOptions::detect_max_side, 160, 8192,
               "frames are scaled down to this longer side to look for faces")
          .Int("klt_window_px", &TrackerOptions::klt_window_px, 5, 101, "optical flow window")
          .Int("klt_levels", &TrackerOptions::klt_levels, 0, 8, "optical flow pyramid levels")
          .Int("flow_face_px", &TrackerOptions::flow_face_px, 40, 4000,
               "larger faces are followed by optical flow on a copy scaled to this face width")
          .Real("flow_check_px", &TrackerOptions::flow_check_px, 0.05, 20.0,
                "forward-backward flow error above which a point's flow is not trusted")
          .Real("detector_pull", &TrackerOptions::detector_pull, 0.0, 1.0,
                "share of the way from the flow to the landmark detector's point per frame "
                "(lower: steadier, higher: follows the detector more closely)")
          .Real("agree_frac", &TrackerOptions::agree_frac, 0.0, 1.0,
                "flow and detector agree within this share of the face size")
          .Real("max_shape_error", &TrackerOptions::max_shape_error, 0.01, 1.0,
                "a shape further than this share of the face size from a face is lost")
          .Choice("face", &TrackerOptions::face,
                  {{"largest", FaceChoice::kLargest},
                   {"centre", FaceChoice::kCentre},
                   {"leftmost", FaceChoice::kLeftmost},
                   {"rightmost", FaceChoice::kRightmost}},
                  "which face a track starts on when several are seen")
          .Choice("on_lost", &TrackerOptions::on_lost,
                  {{"hold", LostPolicy::kHold},
                   {"passthrough", LostPolicy::kPassthrough},
                   {"fail", LostPolicy::kFail}},
                  "a frame without a face: hold the last face, copy the frame unchanged, or fail");
  return table;
}
namespace {

// Whether the known points' box overlaps the picture: a face partly out of the frame does,
// points from a damaged track far outside it do not.
bool InPicture(const Points& points, cv::Size size) {
  const cv::Rect2d box = KnownBounds(points);
  return box.br().x >= 0 && box.br().y >= 0 && box.x < size.width && box.y < size.height;
}

}  // namespace

TrackStage::TrackStage(TrackerOptions options, int n_points, std::unique_ptr<TrackReader> imported,
                       DetectorFuture detector, Backfill backfill)
    : options_(options),
      n_points_(n_points),
      imported_(std::move(imported)),
      loading_(std::move(detector)),
      backfill_mode_(backfill) {
  // Started now, before any decoding, so that a missing model fails at once.
  if (!imported_ && n_points_ == 68 && !loading_.valid()) loading_ = LoadLandmarkDetectorAsync();
}

TrackStage::~TrackStage() = default;

Contract TrackStage::contract() const {
  Contract c{{ImageSlot()}, {SlotOf<TrackResult>()}};
  if (backfill_mode_ == Backfill::kFollowBack) c.provides.insert(SlotOf<FollowedBack>());
  return c;
}

void TrackStage::open(const StreamInfo&, StageContext& ctx) {
  if (imported_) {
    ctx.log->info("points from {}", imported_->source());
    return;
  }
  if (n_points_ != 68)
    throw ConfigError(
        fmt::format("the built-in tracker gives the 68 ibug68 points, the rig has {}: "
                    "give the rig's points with --track-file or --track-dir",
                    n_points_));
  detector_ = loading_.get();
  ctx.log->debug("models: landmarks {} (compiled {}), face detector {}", LandmarkModelPath(),
                 CompiledLandmarkModelPath(), FaceCnnModelPath());
  tracker_ = std::make_unique<FaceTracker>(*detector_, options_);
  if (backfill_mode_ == Backfill::kFollowBack) backfill_ = std::make_unique<TrackBackfill>();
}

void TrackStage::process(Frame& frame, StageContext&) {
  const TrackResult& track = frame.Put(frame.image.empty() ? TrackResult{}
                                       : imported_         ? Imported(frame)
                                                           : tracker_->Track(frame.image));
  if (!frame.image.empty()) {
    (track.found ? found_ : lost_)++;
    if (track.found && KnownBounds(track.points).width < kSmallFacePx) ++small_;
  }
  if (!backfill_) return;
  auto earlier = backfill_->Add(frame.index, frame.image, track, *tracker_);
  if (earlier.empty()) return;
  found_ += static_cast<int64_t>(earlier.size());
  lost_ -= static_cast<int64_t>(earlier.size());
  frame.Put(FollowedBack{std::move(earlier)});  // (after the last use of `track`)
}

TrackResult TrackStage::Imported(const Frame& frame) {
  TrackResult track;
  auto face = imported_->ForFrame(frame.index);
  if (!face) return track;
  if (static_cast<int>(face->points.size()) != n_points_)
    throw RunError(fmt::format("track file: frame {} has {} points, the rig has {}", frame.index,
                               face->points.size(), n_points_));
  track.found = CountKnown(face->points) >= 4;
  if (track.found && !InPicture(face->points, frame.image.size())) {
    track.found = false;  // a damaged track: no face the picture can show
    ++outside_;
  }
  track.points = std::move(face->points);
  track.confidence = face->confidence;
  track.trust = std::move(face->trust);
  track.irises = face->irises;
  return track;
}

StageSummary TrackStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"faces found", found_}, {"frames without a face", lost_}};
  if (backfill_ && backfill_->backfilled() > 0)
    s.counts.push_back({"faces followed back from where first found", backfill_->backfilled()});
  if (found_ == 0)
    s.warnings.push_back(
        "no face was found in any frame (the detectors need a face at least about 20 px wide, "
        "turned less than about 75 degrees, and not mostly covered)");
  if (outside_ > 0)
    s.warnings.push_back(fmt::format(
        "the track file puts the face outside the picture in {}: taken as without a face",
        CountOf(outside_, "frame")));
  if (small_ > 0)
    s.warnings.push_back(
        fmt::format("a face under {} px wide in {}: too small to carry the subject's detail",
                    kSmallFacePx, CountOf(small_, "frame")));
  return s;
}

}  // namespace retarget
