// Expression as motion: the performer's face moving away from its own rest, carried onto the
// subject's (deformation transfer on points; paper eqs. 12-14 applied region by region).
//
// 1. Pose out: a frame's points, the head's pose fitted on the rigid points, are taken back
//    into the head frame (canonical x, y; depth from a 3-D prior shape).
// 2. The performer's rest: a robust estimate from the clip's canonical shapes, region by
//    region (people rest one region while moving another).
// 3. Motion D = P - N_p, scaled per region by the subject's proportions over the
//    performer's (mouth width, eye width, brow height), lands on the subject's neutral.
// 4. Per region, bounded expression weights are fitted to that motion: they choose the
//    geometry and the texture (the real smile photo where the motion is a smile).
// 5. What the rig's expressions cannot show (a mouth opening wider than any photo, a
//    blink) is kept, bounded, as motion of the points.
// The subject's identity lives in its neutral; the performer's only in the motion.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "face/face_layout.h"
#include "face/points.h"
#include "stages/rig/factorization.h"

namespace retarget {

// A frame's points with the head's pose taken out.
struct CanonicalShape {
  bool ok = false;
  OrthoCamera camera;  // head frame -> image
  Points shape;        // per point: head-frame x, y (NaN where unknown)
};

// Fits the camera of `prior` (3-D, head frame) on the known `rigid` points of `image`, then
// places every known point in the head frame at its prior's depth. Not ok with fewer than
// four known rigid points or a degenerate pose.
// `trust` weighs the rigid points (empty: equally).
CanonicalShape Canonicalize(const Points& image, const std::vector<cv::Point3d>& prior,
                            const std::vector<int>& rigid, const PointTrust& trust = {});

// The performer's rest face.
struct PerformerNeutral {
  Points shape;                        // canonical, per point (NaN: never seen)
  std::vector<cv::Point3d> shape3d;    // the same with depth: the pose is taken out with it
  std::vector<int64_t> region_frames;  // per region: the frame that shows its rest best
  int frames = 0;                      // frames it was estimated from
  int64_t given_frame = -1;            // the frame it was taken from when one was named
  cv::Point2d gaze{NAN, NAN};          // where the performer looks ahead (FaceGaze; NaN: unknown)
  bool empty() const { return shape.empty(); }
};

// From the tracked points of the clip's frames (`images[i]` is frame `frames[i]`), starting
// from `prior` (3-D, the subject's): per region, the frames where it is least deformed (the
// mouth least open, least wide and its corners lowest; lids and brows near their usual
// height: blinks, surprise and frowns are brief), each point the median of its main region's
// rest frames. The performer's own depths come from the head's turns: each point's depth is
// the one that keeps its rest position the same at every pose, so that later the pose comes
// out of the performer's points without leaving expression behind.
PerformerNeutral EstimatePerformerNeutral(const std::vector<int64_t>& frames,
                                          const std::vector<Points>& images,
                                          const std::vector<cv::Point3d>& prior,
                                          const std::vector<int>& rigid, const FaceLayout& layout);
// One named frame as the rest (depths from the prior); empty when its pose cannot be fitted.
PerformerNeutral NeutralOfFrame(int64_t frame, const Points& image,
                                const std::vector<cv::Point3d>& prior,
                                const std::vector<int>& rigid, const FaceLayout& layout);

struct TransferOptions {
  double max_extrapolation = 0.2;  // weights may go this far beyond [0, 1]
  double motion_gain = 1.0;        // share of the motion beyond the rig that is kept
  double ridge = 0.005;  // motion (in eye distances) below which a weight is taken for noise
};

struct TransferResult {
  // [region][expression], each sums to 1: for the texture, pulled toward neutral against
  // noise; and for the shape, fitted plainly.
  std::vector<std::vector<double>> region_weights;
  std::vector<std::vector<double>> geometry_weights;
  Points motion;  // per point: canonical motion beyond the rig's expressions (0 where unknown)
  // Per point: its motion was cut at the bound on motion beyond the rig (limits), where the
  // output shows less than the performer does. Empty: none.
  std::vector<bool> cut;
};

// What the cut motion of a frame shows, region by region, as a user reads it: "the mouth
// opens wider", "the brows rise higher", ... (ibug68 features; none without them).
std::vector<std::string> CutMotion(const FaceLayout& layout, const TransferResult& result);
// What photo would show it: "a photo with the mouth open wider", ...
std::string PhotoThatHelps(const std::string& cut_motion);

class ExpressionTransfer {
 public:
  // `subject_neutral`: the subject's neutral canonical shape; `expressions`: each rig
  // expression's canonical shape (same points); `point_weights`: each point's weight in the
  // fit (the jaw line slides along the silhouette and weighs less).
  ExpressionTransfer(FaceLayout layout, Points subject_neutral, std::vector<Points> expressions,
                     int neutral_expression, std::vector<double> point_weights,
                     TransferOptions options);

  // The performer's rest. `scale_regions`: the performer is another person, so motion is
  // scaled by the two faces' proportions; false (self-reenactment): as it is.
  void SetPerformerNeutral(const Points& neutral, bool scale_regions);
  bool has_neutral() const { return !performer_neutral_.empty(); }

  // `trust`: the tracker's per point (empty: all trusted), on top of the point weights.
  TransferResult Transfer(const Points& performer, const PointTrust& trust = {}) const;
  // Imposed weights per region, no motion.
  TransferResult Imposed(const std::vector<std::vector<double>>& region_weights) const;

  // Each point's expression mix: its regions' weights by membership.
  std::vector<std::vector<double>> PointMix(
      const std::vector<std::vector<double>>& region_weights) const;
  // The face's overall mix: each expression's weight in the regions it moves.
  std::vector<double> OverallMix(const std::vector<std::vector<double>>& region_weights) const;

  // Each point's canonical displacement from the subject's neutral: the weights' shapes and
  // the motion beyond them.
  Points Displacement(const TransferResult& result) const;
  // Per region, how far the displacement moved from `before` to `now`, in the subject's eye
  // distances: RMS over its points, or in a fast region its fastest point's move, by its
  // membership (a blink moves a few points far).
  std::vector<double> RegionChange(const TransferResult& now, const TransferResult& before) const;
  // The lids and brows: features that move in a few frames, smoothed by their own rule.
  bool fast_region(size_t region) const { return fast_[region]; }

  const FaceLayout& layout() const { return layout_; }
  // Per point (x, y): how performer motion is scaled onto the subject.
  const std::vector<cv::Point2d>& motion_scale() const { return scale_; }

 private:
  std::vector<double> FitRegion(int region, const Points& target,
                                const std::vector<double>& point_weights, bool ridge) const;
  void KeepClosedPairsApart(const Points& shown, Points* motion) const;

  FaceLayout layout_;
  Points subject_neutral_;
  std::vector<Points> offsets_;  // per expression: canonical displacement from neutral
  int neutral_ = 0;
  std::vector<double> point_weights_;
  TransferOptions options_;
  Points performer_neutral_;
  std::vector<cv::Point2d> scale_;  // per point
  double shut_gain_ = 1;            // the lids' closing motion, more (the tracker's shut eye)
  double size_ = 1;                 // the subject's eye distance (or shape size), canonical
  std::vector<double> noise_;       // per point: motion below this is the tracker's noise
  std::vector<double> upper_;       // per point: its share of the lids and brows
  std::vector<bool> fast_;          // per region: fast_region
  std::vector<double> limit_;       // per point: largest motion beyond the rig, canonical
  std::vector<std::vector<double>> activity_;       // [region][expression]: how much it moves there
  std::vector<std::pair<int, int>> lid_pairs_;      // upper and lower lid points
  std::vector<std::pair<int, int>> closing_pairs_;  // upper and lower lip points, then the lids
};

}  // namespace retarget
