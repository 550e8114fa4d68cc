// The per-frame fit: the subject's face at the performer's pose and expression.
//
// - Pose (paper 3.1): per expression, the 3+3 coefficients and translation of its basis
//   fitted to the tracked rigid points (they do not move with expression), with a robust
//   loss (Huber or Cauchy) and one trim against tracker outliers (Ceres).
// - Expression (paper 3.2-3.3, by region; expression_transfer.h): the frame's points with
//   the pose taken out are compared with the performer's rest. mode relative (the performer
//   is not the subject): their motion from it, in the subject's proportions, is fitted per
//   region with bounded expression weights; what the rig cannot show is kept as motion of
//   the points. The subject keeps its own face: at the performer's rest the output is the
//   subject's neutral. mode absolute (self-reenactment): the same with the subject's own
//   neutral as the rest, so the points themselves are matched.
// - Smoothing: pose, weights and motion each pulled toward the previous frame's, after the
//   robust solve (so real motion is never discounted as an outlier): a one-pole filter whose
//   delay is about pose_smoothing / expression_smoothing frames.
// - Safety: warm start from the previous frame, Ceres silent, termination and finiteness
//   checked, motion eased off continuously as it nears a fold of the mesh; a failed frame
//   falls back to the last good solution.
#pragma once

#include <optional>
#include <vector>

#include "face/face_results.h"
#include "stages/fit/expression_transfer.h"
#include "stages/fit/online_rest.h"
#include "stages/rig/pose_basis.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"

namespace retarget {

enum class FitMode { kRelative, kAbsolute };
enum class RobustLoss { kHuber, kCauchy, kNone };

// Where relative mode finds the performer's rest: the whole clip first (a pass before the
// run), or online as the frames come (one pass; a live input's only way); auto: clip for a
// file, online for a live input.
enum class RestSource { kAuto, kClip, kOnline };

struct FitOptions {
  FitMode mode = FitMode::kRelative;
  RestSource rest = RestSource::kAuto;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_px = 2.0;               // where the robust loss starts to discount a point
  double pose_smoothing = 1.5;        // temporal weight of a still pose; eased by motion
  double expression_smoothing = 1.0;  // temporal weight of expression; delay about as many frames
  double max_extrapolation = 0.2;     // weights may go this far beyond [0, 1]
  double motion_gain = 1.0;           // share of the motion beyond the rig's photos carried over
  double jaw_weight = kJawWeight;     // ibug68 jaw points' weight in the expression fit
  int max_iterations = 25;
};

// The performer's rest from the clip's tracked points (`images[i]` is frame `frames[i]`),
// or the face of the `named` frame (empty when that frame has no face that can be fitted).
PerformerNeutral PerformerRest(const Rig& rig, const RigModel& model,
                               const std::vector<int64_t>& frames,
                               const std::vector<Points>& images, std::optional<int64_t> named);

// The performer's rest found as the frames come (fit.rest: online), starting from the rig's.
OnlineRest OnlineRestFor(const Rig& rig, const RigModel& model);

class FrameFitter {
 public:
  FrameFitter(const Rig& rig, const RigModel& model, FitOptions options);

  // A frame's tracked points with the head's pose taken out (for the performer's rest).
  CanonicalShape Canonical(const Points& tracked, const PointTrust& trust = {}) const;
  // Relative mode: the performer's rest. Until one is set, the first frame fitted is taken
  // as it.
  void SetPerformerNeutral(const PerformerNeutral& neutral);

  // Fits one frame's tracked points (the rig's N points, NaN unknown), each weighed by the
  // tracker's trust in it (a hidden jaw point hardly counts).
  FitResult Fit(const Points& tracked, const PointTrust& trust = {});
  // Imposes expression weights ([region][expression], or one row for every region) instead
  // of fitting them; no motion beyond the rig.
  FitResult FitWithWeights(const Points& tracked,
                           const std::vector<std::vector<double>>& region_weights,
                           const PointTrust& trust = {});

  int neutral_expression() const { return neutral_; }
  const FaceLayout& layout() const { return transfer_.layout(); }

 private:
  // A frame's solution as the fitter keeps it, for warm starts and smoothing.
  struct Solution {
    FitResult result;
    std::vector<PoseCoefficients> poses;  // per expression
    TransferResult expression;
  };

  // Each expression's pose fitted to the tracked rigid points with a robust loss and one trim
  // of wild points (rig_model.h's FitPoses is the plain least squares of a reference image).
  bool FitPosesRobustly(const Points& tracked, const PointTrust& trust,
                        std::vector<PoseCoefficients>* poses, double* residual);
  FitResult Solve(const Points& tracked, const PointTrust& trust, const TransferResult* imposed);
  void Smooth(Solution* solution) const;
  // How far the pose moved since the last frame, squared, in units of a tracker's noise.
  double PoseChange(const Solution& solution) const;
  void Place(Solution* solution) const;  // the points from poses, weights and motion
  // The subject's neutral shape with each point's depth at the expression `mix`.
  std::vector<cv::Point3d> DepthAt(const std::vector<std::vector<double>>& mix) const;

  const Rig& rig_;
  const RigModel& model_;
  FitOptions options_;
  int neutral_ = 0;                    // the subject's neutral expression
  std::vector<double> point_weights_;  // expression fit weights per point
  ExpressionTransfer transfer_;
  std::vector<cv::Point3d> performer_shape_;  // 3-D, head frame: takes the pose out
  Solution last_good_;
  double mesh_sign_ = 0;            // the sign of MeshCoverage on the rig's photos (0: no mesh)
  std::vector<Triangle> foldable_;  // the mesh but inside the openings that close (FoldingShare)
};

}  // namespace retarget
