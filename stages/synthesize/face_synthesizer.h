// The subject's face for given points and expression weights: the blending weights and the
// texture mapping. Prepared once per rig, used per frame or still.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <vector>

#include "face/face_results.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/blend_weights.h"
#include "stages/synthesize/iris_painter.h"
#include "stages/synthesize/lid_painter.h"
#include "stages/synthesize/texture_mapper.h"

namespace retarget {

// Where the subject's irises look: the performer's way (each photo's taken out and drawn
// again, iris_painter.h), or as in the photos.
enum class GazeMode { kFollow, kKeep };

struct SynthesizeOptions {
  int max_sources = 4;          // photos blended per frame
  bool cull_backfaces = true;   // reverse triangles are not drawn (paper 4.2)
  double pose_floor_deg = 2.0;  // pose weight 1 / (angle^power + floor^power)
  double pose_power = 2.0;
  GazeMode gaze = GazeMode::kFollow;
};

// What is drawn: the points, each point's expression mix ([point][expression]); for the
// inside of the eyes, the points as the rig's expressions alone place them; and the
// performer's points, whose jaw line the face's outline follows (either empty: not used).
// And how far the irises move from where the subject looks ahead (GazeInEye units).
struct FaceShape {
  Points points;
  std::vector<std::vector<double>> mix;
  Points rest;
  Points performer;
  cv::Point2d gaze_shift{0, 0};
};
// One mix for every point.
FaceShape UniformShape(const Points& points, const std::vector<double>& expression_weights);

class FaceSynthesizer {
 public:
  FaceSynthesizer(const Rig& rig, const RigModel& model, SynthesizeOptions options);

  // The subject's points for a target: each expression's pose fitted to `target`'s known
  // points (weights per point; empty: PointWeights), mixed by `expression_weights`
  // (eqs. 12-14).
  Points PointsFor(const Points& target, const std::vector<double>& expression_weights,
                   const std::vector<double>& point_weights = {}) const;
  // The subject's points at angles, at `scale` px per head unit, centred at `centre`.
  Points PointsAt(const HeadAngles& angles, const std::vector<double>& expression_weights,
                  double scale, cv::Point2d centre) const;

  // The face drawn on a canvas of `canvas` size, the head at `orientation`
  // (stages/orient/head_orientation.h); nothing drawn when the orientation is not ok.
  // - Texture: each photo weighs by pose and by the expression mix at each point.
  // - An open mouth takes its inside from photos whose mouth is open about as wide, else it
  //   is a dark cavity; an eye closing past the rig's shape is drawn open behind lids that
  //   come down over it (so no eye white is squeezed into a slit).
  // - The outline is the performer's: the jaw points move onto the performer's jaw line and
  //   the ring between them and the inner face is warped with them, so a wider jaw fits a
  //   narrower head.
  // - The face goes on above the brows into the forehead (ibug68), its opacity falling to
  //   nothing at the band's top, so the face's upper edge lies in smooth skin.
  SynthesizedFace Render(const FaceShape& shape, cv::Size canvas,
                         const Orientation& orientation) const;

  const RigModel& model() const { return model_; }
  const Rig& rig() const { return rig_; }

 private:
  const Rig& rig_;
  const RigModel& model_;
  SynthesizeOptions options_;
  std::unique_ptr<TextureMapper> mapper_;
  std::unique_ptr<IrisPainter> irises_;  // GazeMode::kFollow, a layout with eyes
  std::unique_ptr<LidPainter> lids_;     // a layout with eyes
  // Per source and triangle, the share of its weight it gives there: about an open mouth's
  // inside, by how wide its photo's mouth opens (`opening` over the eyes' distance); `given`
  // takes the share of the weight about the mouth that the photos give to its inside.
  std::vector<std::vector<float>> InsideShares(const std::vector<BlendSource>& sources,
                                               const std::vector<std::vector<float>>& point_weights,
                                               double opening, double* given) const;
  // The inside of the mouth shaded dark toward the middle: where no photo has it, and
  // `over_texture` (0..1) of the way over where the photos have it.
  void PaintCavity(SynthesizedFace* face, const Points& points, double over_texture) const;
  // The forehead's points above the brows for a head turned `rotation` at `scale` px per
  // head unit, appended to `points` (the brows' points taken from it).
  void AddForehead(Points* points, const cv::Matx33d& rotation, double scale) const;
  // Eyes at the rig's opening where the frame's closes them further.
  Points InteriorPoints(const FaceShape& shape) const;

  FaceLayout layout_;
  std::vector<double> fit_weights_;  // per point, PointWeights(rig)
  std::vector<Triangle> triangles_;  // the rig's, then the forehead's
  cv::Vec3d forehead_offset_;        // head frame: from a brow point to the band's top
  std::vector<bool> mouth_inside_;   // per triangle
  // Per rig photo, the angle between its view and the face's (blend_weights.h).
  std::vector<double> PhotoAngles(const Points& points, const Orientation& orientation) const;

  std::vector<cv::Matx33d> photo_rotations_;   // per rig photo, for the blending weights
  std::vector<PoseCoefficients> photo_poses_;  // per rig photo, in its expression's basis
  std::vector<int> photo_expressions_;
  std::vector<double> photo_mouth_opening_;  // per rig photo, over the eyes' distance
};

}  // namespace retarget
