#include "stages/track/track_stage.h"

#include <fmt/format.h>

#include "pipeline/error.h"

namespace retarget {

TrackStage::TrackStage(TrackerOptions options, int n_points, std::unique_ptr<TrackReader> imported)
    : options_(options), n_points_(n_points), imported_(std::move(imported)) {}

TrackStage::~TrackStage() = default;

void TrackStage::open(const StreamInfo&, StageContext& ctx) {
  if (imported_) {
    ctx.log->info("points from the track file");
    return;
  }
  if (n_points_ != 68)
    throw ConfigError(
        fmt::format("the built-in tracker gives the 68 ibug68 points, the rig has {}: "
                    "give the rig's points with --track-file or --track-dir",
                    n_points_));
  detector_ = std::make_unique<LandmarkDetector68>();
  tracker_ = std::make_unique<FaceTracker>(*detector_, options_);
}

void TrackStage::process(Frame& frame, StageContext&) {
  frame.track = {};
  if (imported_) {
    if (auto face = imported_->ForFrame(frame.index)) {
      if (static_cast<int>(face->points.size()) != n_points_)
        throw RunError(fmt::format("track file: frame {} has {} points, the rig has {}",
                                   frame.index, face->points.size(), n_points_));
      frame.track.found = CountKnown(face->points) >= 4;
      frame.track.points = std::move(face->points);
      frame.track.confidence = face->confidence;
    }
  } else {
    const TrackResult r = tracker_->Track(frame.image);
    frame.track.found = r.found;
    frame.track.points = r.points;
    frame.track.confidence = r.confidence;
  }
  (frame.track.found ? found_ : lost_)++;
}

StageSummary TrackStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"faces found", found_}, {"frames without a face", lost_}};
  if (found_ == 0) s.warnings.push_back("no face was found in any frame");
  return s;
}

}  // namespace retarget
