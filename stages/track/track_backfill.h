// A face followed back in time into the frames just before it was found. A head that starts
// turned away (further than the frontal detector finds), half hidden or blurred is found only
// once it turns to the camera; the frames before are then tracked backwards from there, by a
// copy of the tracker that found it, as far as the track holds. For whole-clip passes, whose
// results are gathered by frame (the main job's first pass, `retarget track`): a streaming
// pass cannot go back.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <deque>
#include <vector>

#include "face/face_results.h"
#include "stages/track/face_tracker.h"

namespace retarget {

struct BackfilledFace {
  int64_t frame = 0;
  TrackResult track;
};

// Put on the frame where a face was found after frames without one: the faces of those
// frames that tracking back from it reached, oldest first.
struct FollowedBack {
  static constexpr const char* kSlot = "followed back";
  std::vector<BackfilledFace> faces;
};

class TrackBackfill {
 public:
  // How much of the frames without a face is kept, in bytes of grey image: at 720p about 2.5
  // seconds at 30 fps; older frames of a longer gap stay without a face.
  static constexpr size_t kDefaultKeptBytes = size_t{64} << 20;

  explicit TrackBackfill(size_t kept_bytes = kDefaultKeptBytes) : kept_bytes_(kept_bytes) {}

  // Each frame in order (8-bit BGR or grey; empty: a frame that could not be decoded), with
  // the result `forward` has just given for it. A frame without a face is kept; at a found
  // one, returns the faces of the kept frames just before it that `forward`, copied and run
  // backwards, reaches (oldest first).
  std::vector<BackfilledFace> Add(int64_t frame, const cv::Mat& image, const TrackResult& result,
                                  const FaceTracker& forward);
  // Frames given a face by tracking backwards, so far.
  int64_t backfilled() const { return backfilled_; }

 private:
  void Keep(int64_t frame, const cv::Mat& image);
  void Forget();

  size_t kept_bytes_;
  struct Kept {
    int64_t frame;
    cv::Mat gray;
  };
  std::deque<Kept> gap_;  // the frames since the last face, oldest first, consecutive
  size_t bytes_ = 0;
  int64_t backfilled_ = 0;
};

}  // namespace retarget
