#include "stages/synthesize/face_synthesizer.h"

#include "pipeline/error.h"

namespace retarget {

const OptionTable<SynthesizeOptions>& SynthesizeOptions::Table() {
  static const auto table =
      OptionTable<SynthesizeOptions>("synthesize")
          .Int("max_sources", &SynthesizeOptions::max_sources, 1, 16,
               "rig photos blended into each face")
          .Bool("cull_backfaces", &SynthesizeOptions::cull_backfaces,
                "leave out triangles turned away from the camera")
          .Real("pose_floor_deg", &SynthesizeOptions::pose_floor_deg, 0.1, 90.0,
                "pose weights are 1 / (angle^power + floor^power)")
          .Real("pose_power", &SynthesizeOptions::pose_power, 0.5, 8.0,
                "how fast a photo's weight falls with its angle to the target (paper: 2)");
  return table;
}

namespace {

std::vector<TexturePhoto> Photos(const Rig& rig) {
  std::vector<TexturePhoto> photos;
  for (const auto& p : rig.photos) {
    if (p.image.empty()) throw RunError(rig.folder + ": " + p.file + ": image not loaded");
    photos.push_back({p.image, p.points});
  }
  return photos;
}

}  // namespace

FaceSynthesizer::FaceSynthesizer(const Rig& rig, const RigModel& model, SynthesizeOptions options)
    : rig_(rig), model_(model), options_(options), mapper_(Photos(rig), rig.triangles) {
  for (size_t i = 0; i < rig.photos.size(); ++i) {
    photo_rotations_.push_back(model.cameras[i].rotation);
    photo_expressions_.push_back(rig.photos[i].expression);
  }
}

Points FaceSynthesizer::PointsFor(const Points& target,
                                  const std::vector<double>& expression_weights,
                                  const std::vector<double>& point_weights) const {
  return MixExpressions(
      model_, FitPoses(model_, target, point_weights.empty() ? PointWeights(rig_) : point_weights),
      expression_weights);
}

Points FaceSynthesizer::PointsAt(const HeadAngles& angles,
                                 const std::vector<double>& expression_weights, double scale,
                                 cv::Point2d centre) const {
  return PointsFor(ControlPointsAt(model_, rig_.n_points, angles, scale, centre),
                   expression_weights);
}

SynthesizedFace FaceSynthesizer::Render(const Points& points,
                                        const std::vector<double>& expression_weights,
                                        cv::Size canvas, const Orientation& orientation) const {
  if (!orientation.ok) return {};
  const std::vector<BlendSource> sources =
      BlendWeights(photo_rotations_, photo_expressions_, orientation.rotation, expression_weights,
                   {options_.max_sources, options_.pose_floor_deg, options_.pose_power});
  SynthesizedFace face =
      mapper_.Synthesize({points, orientation.depth, sources, canvas, options_.cull_backfaces});
  face.sources = sources;
  return face;
}

}  // namespace retarget
