// A face given by a few points (an imported track that marks nine of them, as the paper's
// Fig. 5 does) completed from what the rig knows: its expressions' 3-D shapes (from
// factorization) posed by a rigid camera and mixed by expression weights, fitted together to
// the given points, with a prior that keeps the weights near the neutral face where the points
// say little. The points not given are predicted from that fit.
//
// Why before the fit and not inside it: the fit takes the head's pose from the rig's rigid
// points alone (the nose and the eye corners), and four eye corners lie near one line, so its
// affine pose has a free direction and the face flies off; the other given points (the nose's
// base, the mouth's corners, the jaw's ends) fix it only together with the expression, which
// this fit solves for. Every later stage then sees a whole face: the pose, the expression, the
// outline the compositor follows.
#pragma once

#include <vector>

#include "face/points.h"
#include "stages/rig/factorization.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"

namespace retarget {

// How much a predicted point counts against a given one in the fit that follows.
constexpr double kPredictedTrust = 0.3;

struct CompletedPoints {
  bool ok = false;   // false: too few given points (fewer than 4) or no fit: nothing predicted
  Points points;     // the given points as they are, the others predicted
  PointTrust trust;  // the given points' trust, kPredictedTrust times it for the predicted
  OrthoCamera camera;
  std::vector<double> weights;  // per expression, summing to 1
  int predicted = 0;
};

class PointCompletion {
 public:
  PointCompletion(const Rig& rig, const RigModel& model);

  // `given`: the rig's N points, NaN where not given. All given: returned as they are (ok).
  CompletedPoints Complete(const Points& given, const PointTrust& trust = {}) const;

 private:
  // Whether the given rigid points fix the fit's affine pose as well as all of them would.
  bool PoseDetermined(const Points& given) const;
  // The conditioning of the neutral basis's rows of these points (with the translation).
  double Conditioning(const std::vector<int>& points) const;

  std::vector<std::vector<cv::Point3d>> shapes_;  // per expression, head frame
  cv::Mat basis_;                                 // the neutral pose basis, N x 3
  std::vector<int> rigid_;
  double rigid_conditioning_ = 0;  // of all the rigid points
  int neutral_ = 0;
  std::vector<double> point_weights_;  // the jaw's outline slides and counts less
  double face_size_ = 1;  // the neutral shape's RMS radius, head units (the prior's unit)
};

}  // namespace retarget
