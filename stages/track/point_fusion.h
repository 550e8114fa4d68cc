// How the tracker joins a frame's two readings of the 68 points: the previous points carried
// by optical flow, and the landmark predictor's fresh ones.
//
// - Where they agree (within agree_frac of the face's size), the flow pulled a little toward
//   the predictor (no jitter, no drift).
// - Where they part, toward the predictor by `apart_pull` (all the way while the head is
//   turned little: it follows a blink or a fast mouth that the flow lags).
// - Except the inner points no expression moves (eye corners, nose): the head carries them
//   together from the last frame (the temples are left out: they are the outline's, and slide
//   along it as the head turns), so where one reading moves one of them away from the
//   others' common motion, that reading misread it (the flow's window at an eye corner
//   dragged by the iris in a saccade, the predictor's corner pulled the same way, a nose tip
//   moved by a shadow): its point is carried by the common motion instead. A predictor's
//   point that strayed still pulls as where the two agree, so that were it right after all
//   (the last frame's point was the wrong one), the point gets there within a few frames.
// - And the mouth, where the predictor's upper lip jumps against the head while the flow's
//   moves with it: the upper lip hangs from the skull and moves little in a frame, so the
//   predictor took another edge for the lips, and its mouth pulls as a strayed point does.
// - And the eye corners in a saccade: their flow windows hold part of the eyeball, which
//   drags them a few pixels a frame, under the reach, while the iris moves along the eye
//   (d0: 12 px there and back while the predictor's corners held within 2). Then the head's
//   common motion carries them (`corner_carry` of the way), the predictor pulling as ever.
//   Only then: in a blink the lids cover the iris, and the corners' own flow holds them
//   where a misread closing eye pulls the predictor's.
#pragma once

#include <array>

#include "face/points.h"

namespace retarget {

// The ibug68 points no expression moves: temples, the nose's bridge and base, eye corners.
inline constexpr int kIbug68RigidPoints[] = {0, 16, 27, 28, 29, 30, 31, 35, 36, 39, 42, 45};
// Of them, those inside the outline, which a turn of the head moves together.
inline constexpr int kIbug68InnerRigidPoints[] = {27, 28, 29, 30, 31, 35, 36, 39, 42, 45};
// Each eye's corners (outer, inner), whose flow windows hold part of the eyeball.
inline constexpr int kIbug68EyeCorners[][2] = {{36, 39}, {45, 42}};
// The upper lip's outer middle, which hangs from the skull (its inner edge rolls up as the
// lips part fast: a child's surprised "O", d11); the mouth's points.
inline constexpr int kIbug68UpperLip[] = {50, 51, 52};
inline constexpr int kIbug68Mouth[] = {48, 67};  // first and last
inline constexpr int kIbug68Brows[] = {17, 18, 19, 20, 21, 22, 23, 24, 25, 26};

struct FusionOptions {
  double agree_frac = 0.04;  // agreement, a share of the face's size
  double pull = 0.2;         // where they agree: share of the way to the predictor
  double apart_pull = 1.0;   // where they part: share of the way to the predictor
  // In a saccade, the share of the eye corners' flow taken by the head's motion instead.
  double corner_carry = 0;
};

// Each eye's iris motion from the last frame (image px; NaN where it was not seen in both).
using IrisMotion = std::array<cv::Point2d, 2>;
inline const IrisMotion kIrisesUnseen = {cv::Point2d(NAN, NAN), cv::Point2d(NAN, NAN)};

// `previous`: the last frame's points; `predicted`: the predictor's now; `flowed`: the
// previous carried by the flow (NaN where it failed; empty when it did not run); `size`: the
// face's size in pixels; `irises`: how each eye's iris moved.
Points FusePoints(const Points& previous, const Points& predicted, const Points& flowed,
                  double size, const FusionOptions& options,
                  const IrisMotion& irises = kIrisesUnseen);

}  // namespace retarget
