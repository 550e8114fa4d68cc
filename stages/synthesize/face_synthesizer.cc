#include "stages/synthesize/face_synthesizer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "base/error.h"
#include "base/statistics.h"
#include "stages/rig/factorization.h"

namespace retarget {

namespace {

// An open mouth (inner lips apart by this share of the eyes' distance) needs an inside: the
// rule below eases in between these openings.
constexpr double kOpenMouthFrom = 0.03, kOpenMouthTo = 0.05;
// A photo gives the inside of a mouth open about as wide as its own: all of its weight from
// this share of the frame's opening, none below that one, eased between (a switch at one
// share popped the inside from one photo's to another's, or to the cavity).
constexpr double kInsideFullShare = 0.65, kInsideNoShare = 0.35;

// How much of its weight a photo whose mouth opens `photo_opening` gives to the inside of a
// mouth that opens `opening`.
float InsideShare(double photo_opening, double opening) {
  const double rule = Smoothstep(kOpenMouthFrom, kOpenMouthTo, opening);
  const double own =
      opening > 0 ? Smoothstep(kInsideNoShare, kInsideFullShare, photo_opening / opening) : 1;
  return static_cast<float>(1 - rule * (1 - own));
}

std::vector<TexturePhoto> Photos(const Rig& rig) {
  std::vector<TexturePhoto> photos;
  for (const auto& p : rig.photos) {
    if (p.image.empty()) throw RunError(rig.folder + ": " + p.file + ": image not loaded");
    photos.push_back({p.image, p.points});
  }
  return photos;
}

// The inner lips' opening over the eyes' distance; 0 without those features.
double MouthOpening(const Points& p, const FaceLayout& l) {
  if (!l.has_features()) return 0;
  const double eyes = EyeDistance(p, l);
  return eyes > 0 ? cv::norm(p[l.lip_centres[1]] - p[l.lip_centres[0]]) / eyes : 0;
}

// Layer 0, drawn first: triangles inside the mouth opening or an eye.
std::vector<int> Layers(const std::vector<Triangle>& mesh, const FaceLayout& l) {
  std::vector<int> layers(mesh.size(), 1);
  if (!l.has_features()) return layers;
  for (size_t t = 0; t < mesh.size(); ++t)
    if (InOpening(mesh[t], l)) layers[t] = 0;
  return layers;
}

// The forehead band's height above the brows and its slope back, as shares of the eyes'
// distance (the head frame's y points down, z away from the camera).
constexpr double kForeheadHeight = 0.5, kForeheadSlope = 0.15;

// The band above the brows: a strip of triangles from each brow point to the forehead point
// above it, closed at the temples against the jaw's ends. `first` is the forehead points'
// first index; oriented like `mesh` on `shape`.
std::vector<Triangle> ForeheadTriangles(const FaceLayout& l, int first, const Points& shape,
                                        const std::vector<Triangle>& mesh) {
  std::vector<Triangle> out;
  const int n = static_cast<int>(l.brows.size());
  for (int i = 0; i + 1 < n; ++i) {
    out.emplace_back(l.brows[i], l.brows[i + 1], first + i);
    out.emplace_back(l.brows[i + 1], first + i + 1, first + i);
  }
  out.emplace_back(l.jaw.front(), l.brows.front(), first);
  out.emplace_back(l.jaw.back(), first + n - 1, l.brows.back());
  double sign = 0;
  for (const auto& t : mesh) sign += SignedArea(shape, t);
  for (auto& t : out)
    if ((SignedArea(shape, t) > 0) != (sign > 0)) std::swap(t[1], t[2]);
  return out;
}

}  // namespace

FaceShape UniformShape(const Points& points, const std::vector<double>& expression_weights) {
  return {
      points, std::vector<std::vector<double>>(points.size(), expression_weights), {}, {}, {0, 0}};
}

FaceSynthesizer::FaceSynthesizer(const Rig& rig, const RigModel& model, SynthesizeOptions options)
    : rig_(rig),
      model_(model),
      options_(options),
      layout_(LayoutOf(rig)),
      fit_weights_(PointWeights(rig)),
      triangles_(rig.triangles) {
  std::vector<TexturePhoto> photos = Photos(rig);
  if (layout_.has_features()) {
    const auto& neutral = model.shapes[0];
    const double eyes =
        cv::norm(Centroid(neutral, layout_.eyes[1]) - Centroid(neutral, layout_.eyes[0]));
    forehead_offset_ = {0, -kForeheadHeight * eyes, kForeheadSlope * eyes};
    for (size_t i = 0; i < photos.size(); ++i)
      AddForehead(&photos[i].points, model.cameras[i].rotation, model.cameras[i].scale);
    const auto band =
        ForeheadTriangles(layout_, rig.n_points, photos.front().points, rig.triangles);
    triangles_.insert(triangles_.end(), band.begin(), band.end());
  }
  if (options_.gaze == GazeMode::kFollow && layout_.has_features()) {
    std::vector<std::array<cv::Point2d, 2>> given;
    for (const auto& p : rig.photos) given.push_back(p.irises);
    irises_ = std::make_unique<IrisPainter>(&photos, layout_, given);
    if (!irises_->active()) irises_.reset();
  }
  if (layout_.has_features()) lids_ = std::make_unique<LidPainter>(photos, layout_);
  std::vector<int> layers = Layers(triangles_, layout_);
  mapper_ = std::make_unique<TextureMapper>(std::move(photos), triangles_, layers);
  for (const auto& t : triangles_)
    mouth_inside_.push_back(layout_.has_features() && AllIn(t, layout_.inner_lips));
  for (size_t i = 0; i < rig.photos.size(); ++i) {
    photo_rotations_.push_back(model.cameras[i].rotation);
    photo_poses_.push_back(model.bases[rig.photos[i].expression].Fit(rig.photos[i].points));
    photo_expressions_.push_back(rig.photos[i].expression);
    photo_mouth_opening_.push_back(MouthOpening(rig.photos[i].points, layout_));
  }
}

void FaceSynthesizer::AddForehead(Points* points, const cv::Matx33d& rotation, double scale) const {
  const cv::Vec3d up = rotation * forehead_offset_;
  for (int b : layout_.brows)
    points->push_back((*points)[b] + cv::Point2d(scale * up[0], scale * up[1]));
}

Points FaceSynthesizer::PointsFor(const Points& target,
                                  const std::vector<double>& expression_weights,
                                  const std::vector<double>& point_weights) const {
  return MixExpressions(
      model_, FitPoses(model_, target, point_weights.empty() ? fit_weights_ : point_weights),
      expression_weights);
}

Points FaceSynthesizer::PointsAt(const HeadAngles& angles,
                                 const std::vector<double>& expression_weights, double scale,
                                 cv::Point2d centre) const {
  return PointsFor(ControlPointsAt(model_, rig_.n_points, angles, scale, centre),
                   expression_weights);
}

std::vector<double> FaceSynthesizer::PhotoAngles(const Points& points,
                                                 const Orientation& orientation) const {
  if (AnglesMeasured(model_.orientation_source))
    return AnglesTo(photo_rotations_, orientation.rotation);
  // Two poses: angles are not known, so each photo's view is compared with the face's in its
  // expression's basis.
  std::vector<PoseCoefficients> poses;
  try {
    poses = FitPoses(model_, points, fit_weights_);
  } catch (const RunError&) {
    return AnglesTo(photo_rotations_, orientation.rotation);
  }
  std::vector<double> angles;
  for (size_t i = 0; i < rig_.photos.size(); ++i) {
    const int e = rig_.photos[i].expression;
    angles.push_back(ViewAngleDeg(poses[e], photo_poses_[i]));
  }
  return angles;
}

Points FaceSynthesizer::InteriorPoints(const FaceShape& shape) const {
  if (!layout_.has_features() || shape.rest.empty()) return {};
  Points inside = shape.points;
  for (int eye = 0; eye < 2; ++eye)
    if (EyeOpening(shape.points, layout_, eye) < EyeOpening(shape.rest, layout_, eye))
      for (int k : layout_.eyes[eye]) inside[k] = shape.rest[k];
  return inside;
}

SynthesizedFace FaceSynthesizer::Render(const FaceShape& shape, cv::Size canvas,
                                        const Orientation& orientation) const {
  if (!orientation.ok) return {};
  const int n = rig_.n_points;
  if (shape.points.size() != size_t(n) || shape.mix.size() != size_t(n))
    throw RunError("synthesize: a face needs the rig's points, each with its expression mix");
  // The drawn points: the jaw on the performer's jaw line, the forehead above the brows.
  Points drawn = shape.points;
  if (!shape.performer.empty() && layout_.has_features())
    for (int k : layout_.jaw)
      if (IsKnown(shape.performer[k])) drawn[k] = shape.performer[k];
  std::vector<double> depth = orientation.depth;
  std::vector<std::vector<double>> mix = shape.mix;
  std::vector<float> alpha;
  Points interior = InteriorPoints(shape);
  const Points placement = interior.empty() ? shape.points : interior;
  if (layout_.has_features()) {
    double scale = 1;
    try {
      scale = FitOrthoCamera(model_.shapes[0], shape.points).scale;
    } catch (const RunError&) {
      return {};
    }
    AddForehead(&drawn, orientation.rotation, scale);
    const double dz = (orientation.rotation * forehead_offset_)[2];
    alpha.assign(drawn.size(), 1.f);
    for (size_t i = 0; i < layout_.brows.size(); ++i) {
      const int b = layout_.brows[i];
      if (!depth.empty()) depth.push_back(depth[b] + dz);
      mix.push_back(mix[b]);
      alpha[n + i] = 0.f;
    }
    if (!interior.empty())
      for (size_t i = n; i < drawn.size(); ++i) interior.push_back(drawn[i]);
  }
  PointBlend blend =
      BlendPointWeights(PhotoAngles(shape.points, orientation), photo_expressions_, mix,
                        {options_.max_sources, options_.pose_floor_deg, options_.pose_power});
  FaceRequest request{drawn, depth, blend.sources, canvas, options_.cull_backfaces};
  request.point_weights = std::move(blend.point_weights);
  request.interior_points = std::move(interior);
  request.point_alpha = std::move(alpha);
  // An open mouth takes its inside only from photos open about as wide; what they do not
  // give of it is the cavity's.
  const double opening = MouthOpening(shape.points, layout_);
  double inside_given = 1;
  if (opening > kOpenMouthFrom)
    request.shares = InsideShares(request.sources, request.point_weights, opening, &inside_given);
  SynthesizedFace face = mapper_->Synthesize(request);
  face.sources = blend.sources;
  if (opening > kOpenMouthFrom) PaintCavity(&face, shape.points, 1 - inside_given);
  if (irises_) irises_->Paint(&face, drawn, placement, shape.gaze_shift, blend.sources);
  if (lids_) lids_->Paint(&face, drawn, shape.rest, blend.sources, canvas);
  // The outline: the jaw, then the forehead's top back (or the rig's outline, if any).
  face.outline = layout_.has_features() ? layout_.jaw : FaceOutline(rig_);
  if (layout_.has_features())
    for (int i = static_cast<int>(layout_.brows.size()) - 1; i >= 0; --i)
      face.outline.push_back(n + i);
  face.points = std::move(drawn);
  return face;
}

std::vector<std::vector<float>> FaceSynthesizer::InsideShares(
    const std::vector<BlendSource>& sources, const std::vector<std::vector<float>>& point_weights,
    double opening, double* given) const {
  std::vector<std::vector<float>> shares(sources.size(),
                                         std::vector<float>(triangles_.size(), 1.f));
  double total = 0, giving = 0;
  for (size_t s = 0; s < sources.size(); ++s) {
    const float share = InsideShare(photo_mouth_opening_[sources[s].photo], opening);
    for (size_t t = 0; t < triangles_.size(); ++t)
      if (mouth_inside_[t]) shares[s][t] = share;
    // The source's weight about the mouth: its weight at the inner lips' points.
    double weight = 0;
    for (int k : layout_.inner_lips)
      weight += point_weights.empty() ? sources[s].weight : point_weights[s][k];
    total += weight, giving += share * weight;
  }
  *given = total > 0 ? giving / total : 0;
  return shares;
}

void FaceSynthesizer::PaintCavity(SynthesizedFace* face, const Points& points,
                                  double over_texture) const {
  if (face->roi.empty()) return;
  // The pixels of the mouth's inside: 255 where no photo textured them, else how much of
  // the cavity goes over the photos' texture there.
  const uchar over = cv::saturate_cast<uchar>(255 * over_texture);
  cv::Mat cavity = cv::Mat::zeros(face->roi.size(), CV_8U);
  for (int y = 0; y < cavity.rows; ++y) {
    const int* t = face->triangles.ptr<int>(y);
    const uchar* m = face->mask.ptr<uchar>(y);
    uchar* c = cavity.ptr<uchar>(y);
    for (int x = 0; x < cavity.cols; ++x)
      c[x] = t[x] >= 0 && mouth_inside_[t[x]] ? (m[x] ? over : 255) : 0;
  }
  if (cv::countNonZero(cavity) == 0) return;
  // Darker away from the lips: the mouth's depth in shadow, smooth (a blurred distance, so no
  // ridge shows where the distances from two lips meet).
  const double gap = cv::norm(points[layout_.lip_centres[1]] - points[layout_.lip_centres[0]]);
  const double reach = std::max(1.0, 0.4 * gap);
  cv::Mat depth;
  cv::copyMakeBorder(cavity, depth, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(depth, depth, cv::DIST_L2, cv::DIST_MASK_3);
  depth = depth(cv::Rect(1, 1, cavity.cols, cavity.rows)) * (1.0 / reach);
  cv::min(depth, 1.0, depth);
  cv::GaussianBlur(depth, depth, {0, 0}, std::max(0.5, reach / 3));
  const cv::Vec3f edge(40, 38, 92), deep(16, 13, 34);  // BGR: lip shadow to throat
  for (int y = 0; y < cavity.rows; ++y) {
    const uchar* c = cavity.ptr<uchar>(y);
    const float* d = depth.ptr<float>(y);
    cv::Vec3b* p = face->bgr.ptr<cv::Vec3b>(y);
    uchar* m = face->mask.ptr<uchar>(y);
    for (int x = 0; x < cavity.cols; ++x) {
      if (!c[x]) continue;
      const float a = std::sqrt(std::min(1.f, d[x]));
      const float share = c[x] / 255.f;
      const cv::Vec3f v = share * ((1 - a) * edge + a * deep) + (1 - share) * cv::Vec3f(p[x]);
      p[x] = cv::Vec3b(cv::saturate_cast<uchar>(v[0]), cv::saturate_cast<uchar>(v[1]),
                       cv::saturate_cast<uchar>(v[2]));
      m[x] = 255;
    }
  }
}

}  // namespace retarget
