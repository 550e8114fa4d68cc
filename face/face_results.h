// What the face stages find for a frame: one type per result. Each is a frame slot (its
// kSlot names it in contracts and messages): the stage that finds it puts it on the frame,
// later stages read it.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "face/head_pose.h"
#include "face/iris.h"
#include "face/points.h"

namespace retarget {

// What a frame without a face gets: the last face held, the frame passed through, or the
// run failed.
enum class LostPolicy { kHold, kPassthrough, kFail };

// The performer's face points in a frame.
struct TrackResult {
  static constexpr const char* kSlot = "track";
  bool found = false;
  Points points;          // the rig's N points when found (NaN: unknown)
  double confidence = 0;  // 0..1
  PointTrust trust;       // per point (empty: all trusted, none hidden)
  bool detected = false;  // a face detection ran this frame
  // The head's angles from the mean face, fitted with the trust (none: not fitted).
  std::optional<HeadAngles> angles;
  // Each eye's iris (ibug68: the image-left eye, 36-41, first), not found where the lids
  // cover it or the scheme has no eyes.
  std::array<Iris, 2> irises;
};

// The subject's face fitted to a frame: its points and expression.
struct FitResult {
  static constexpr const char* kSlot = "fit";
  bool ok = false;              // false: nothing fitted yet (no good frame so far)
  bool fell_back = false;       // this frame failed; the last good solution is used
  bool extrapolating = false;   // expression weights beyond what the rig's photos span
  Points points;                // the subject's N points in the frame
  std::vector<double> weights;  // per rig expression, the face's overall mix (sum 1)
  // Expression by region (FaceLayout): [region][expression], each sums to 1; and each
  // point's mix of the expressions, [point][expression], for shape and texture alike.
  std::vector<std::vector<double>> region_weights;
  std::vector<std::vector<double>> point_weights;
  // The points as the rig's expressions alone place them, before the motion beyond them.
  Points rest_points;
  double motion_px = 0;    // RMS motion beyond the rig's expressions
  double residual_px = 0;  // RMS distance of the fitted rigid points to the tracked
  // The performer's gaze as followed (where the irises sit in the eyes, GazeInEye: along the
  // corners 0..1, across over the eye's width; held while the lids cover them), and how far
  // it is from where the performer looks ahead: the subject's irises move by as much. None
  // before the performer's irises are first seen.
  std::optional<cv::Point2d> gaze;
  cv::Point2d gaze_shift{0, 0};
  // Where the performer moves further than the rig's photos and the bound on motion beyond
  // them allow, so the output shows less: "the mouth opens wider", ... (CutMotion).
  std::vector<std::string> cut_motion;
};

// The subject's head orientation in a frame, for blending, culling and depth order.
struct Orientation {
  static constexpr const char* kSlot = "orientation";
  bool ok = false;
  cv::Matx33d rotation = cv::Matx33d::eye();  // camera point = rotation * head point
  HeadAngles angles;
  std::vector<double> depth;  // camera-space z per point (larger: farther)
  bool beyond_rig = false;    // turned further than the rig's photos
};

// A rig photo's share of a synthesized face's texture.
struct BlendSource {
  int photo = 0;
  double weight = 0;
};

// The subject's face drawn for a frame.
struct SynthesizedFace {
  static constexpr const char* kSlot = "face";
  cv::Rect roi;       // where in the frame; empty when nothing is visible
  cv::Mat bgr;        // roi-sized, 8-bit BGR
  cv::Mat mask;       // roi-sized, 8-bit opacity: 255 on the face, less toward the forehead's top
  cv::Mat triangles;  // roi-sized, 32-bit: triangle index, -1 none
  int culled = 0;     // reverse (back-facing) triangles not drawn
  int drawn = 0;
  std::vector<BlendSource> sources;  // photos and weights (sum 1)
  // Where the face was drawn, in frame pixels: the rig's N points (the jaw on the performer's
  // outline where it is known), then the points the face is extended by (the forehead).
  Points points;
  std::vector<int> outline;  // the drawn face's outline polygon, indices into `points`
};

// Why `face` shows (almost) nothing, or "" when it shows a face: outside the canvas, or
// under a tenth of its triangles drawn (the rest turned away from the camera).
inline std::string NothingDrawn(const SynthesizedFace& face) {
  const int total = face.drawn + face.culled;
  if (face.roi.empty() || face.points.empty()) return "the face is outside the picture";
  if (face.drawn == 0 || 10 * face.drawn < total)
    return std::to_string(face.culled) + " of " + std::to_string(total) +
           " triangles are turned away from the camera (a mesh whose triangles go round the "
           "wrong way, or a pose beyond what the photos show)";
  return "";
}

}  // namespace retarget
