#include "app/side_outputs.h"

#include "media/image_io.h"
#include "stages/track/track_backfill.h"
#include "stages/track/track_stage.h"

namespace retarget {
namespace {

// What the track records of a frame: points, confidence, each point's trust, head angles,
// irises.
TrackedFace TrackedFaceOf(int64_t frame, const TrackResult& track) {
  TrackedFace face;
  face.frame = frame;
  face.points = track.points;
  face.confidence = track.confidence;
  face.trust = track.trust;
  face.angles = track.angles;  // the tracker's fit, not a second one
  face.irises = track.irises;
  return face;
}

}  // namespace

void PlotStage::commit() { WriteImageSafely(path_, plot_.Draw(), overwrite_); }

Contract TrackedFacesStage::contract() const { return {{SlotOf<TrackResult>()}, {}}; }

void TrackedFacesStage::process(Frame& frame, StageContext&) {
  if (const auto* back = frame.Find<FollowedBack>())
    for (const auto& face : back->faces) take_(TrackedFaceOf(face.frame, face.track));
  const TrackResult& track = frame.Get<TrackResult>();
  if (track.found) take_(TrackedFaceOf(frame.index, track));
}

}  // namespace retarget
