// The per-frame fit (SPEC section 1 step 3): the pose coefficients of each expression's
// basis and the expression weights that express a tracked frame, solved with Ceres.
//
// - Pose: per expression, the 3+3 coefficients and translation of its basis fitted to the
//   tracked rigid points (they do not move with expression), robust loss (Huber or Cauchy)
//   against tracker outliers.
// - Expression: the weights b_j mixing the expressions' views at that pose (paper eqs.
//   12-14), fitted on all points; bounded to [-max_extrapolation, 1 + max_extrapolation],
//   summing to one (the neutral expression takes 1 - the others).
//   mode relative (performer is not the subject): the weights fitted on the performer's
//   neutral frame are their identity as the subject's basis sees it; each frame's weights
//   are taken relative to them, so the performer's face shape does not become an expression
//   and the subject keeps its own. The subject's views are evaluated at the current pose in
//   3-D, so turning the head does not leak into the expression. absolute
//   (self-reenactment): the points themselves are matched.
// - Smoothing: pose and expression are each pulled toward the previous frame's solution,
//   after the robust solve (so real motion is never discounted as an outlier): a one-pole
//   filter whose delay is about pose_smoothing / expression_smoothing frames.
// - Safety: warm start from the previous frame, Ceres silent, termination and finiteness
//   checked; a failed frame falls back to the last good solution.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pipeline/options.h"
#include "stages/face/face_results.h"
#include "stages/rig/pose_basis.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"

namespace retarget {

enum class FitMode { kRelative, kAbsolute };
enum class RobustLoss { kHuber, kCauchy, kNone };

struct FitOptions {
  FitMode mode = FitMode::kRelative;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_px = 2.0;               // where the robust loss starts to discount a point
  double pose_smoothing = 0.5;        // temporal weight of pose; delay about this many frames
  double expression_smoothing = 1.0;  // temporal weight of expression; delay about as many frames
  double max_extrapolation = 0.2;     // weights may go this far beyond [0, 1]
  double jaw_weight = kJawWeight;     // ibug68 jaw points' weight in the expression fit
  int max_iterations = 25;

  static const OptionTable<FitOptions>& Table();
};

// A frame's solution as the fitter keeps it: the result and each expression's pose.
struct FitSolution {
  FitResult result;
  std::vector<PoseCoefficients> poses;  // per expression
};

class FrameFitter {
 public:
  FrameFitter(const Rig& rig, const RigModel& model, FitOptions options);

  // Fits one frame's tracked points (the rig's N points, NaN unknown). In relative mode the
  // first call with `neutral` true (or, if none, the first fitted frame) sets the performer's
  // neutral reference.
  FitResult Fit(const Points& tracked, bool neutral = false);
  // Imposes expression weights (an expression track) instead of fitting them.
  FitResult FitWithWeights(const Points& tracked, const std::vector<double>& weights);

  int neutral_expression() const { return neutral_; }

 private:
  bool FitPoses(const Points& tracked, std::vector<PoseCoefficients>* poses, double* residual);
  bool FitWeights(const Points& tracked, const std::vector<PoseCoefficients>& poses,
                  std::vector<double>* weights);
  void Smooth(FitSolution* solution) const;
  void RemoveBias(std::vector<double>* weights) const;

  const Rig& rig_;
  const RigModel& model_;
  FitOptions options_;
  int neutral_ = 0;                    // the subject's neutral expression
  std::vector<double> point_weights_;  // expression fit weights per point
  std::vector<double> bias_;  // relative mode: the raw weights of the performer's neutral frame
  FitSolution last_good_;
  double mesh_sign_ = 0;  // the sign of MeshCoverage on the rig's photos (0: no mesh)
};

}  // namespace retarget
