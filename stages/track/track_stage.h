// The track stage: the built-in tracker (68 points, ibug68 rigs) or an imported track.
#pragma once

#include <functional>
#include <memory>

#include "pipeline/options.h"
#include "pipeline/stage.h"
#include "stages/track/face_tracker.h"
#include "stages/track/track_backfill.h"
#include "stages/track/track_io.h"

namespace retarget {

// The configuration's section for TrackerOptions (config/default.yaml).
const OptionTable<TrackerOptions>& TableOf(const TrackerOptions&);

// Whole-clip passes follow a face found after frames without one back into them
// (track_backfill.h); the main job does not.
enum class Backfill { kNone, kFollowBack };

class TrackStage : public FrameStage {
 public:
  // `imported` null: the built-in tracker (needs n_points == 68), with `detector` (loaded
  // here when not given). With Backfill::kFollowBack (whole-clip passes), a face found after frames
  // without one is also tracked back into them, and put on its frame as FollowedBack.
  TrackStage(TrackerOptions options, int n_points, std::unique_ptr<TrackReader> imported,
             DetectorFuture detector = {}, Backfill backfill = Backfill::kNone);
  ~TrackStage() override;
  std::string_view name() const override { return "track"; }
  // Reading a track is light; tracking is not.
  bool light() const override { return imported_ != nullptr; }
  bool reads_whole_image() const override { return !imported_; }  // the tracker does
  Contract contract() const override;
  void open(const StreamInfo& stream, StageContext& ctx) override;
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;

 private:
  TrackResult Imported(const Frame& frame);

  TrackerOptions options_;
  int n_points_;
  std::unique_ptr<TrackReader> imported_;
  DetectorFuture loading_;
  std::shared_ptr<const LandmarkDetector68> detector_;
  std::unique_ptr<FaceTracker> tracker_;
  std::unique_ptr<TrackBackfill> backfill_;  // with Backfill::kFollowBack
  // Faces narrower than this are tracked but warned of: too few pixels for the subject.
  static constexpr double kSmallFacePx = 64;
  int64_t found_ = 0, lost_ = 0, small_ = 0, outside_ = 0;
  Backfill backfill_mode_;
};

}  // namespace retarget
