#include "app/rig_commands.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "base/error.h"
#include "base/safe_output.h"
#include "base/text.h"
#include "media/image_file.h"
#include "media/image_io.h"
#include "pipeline/logging.h"
#include "pipeline/options.h"
#include "stages/composite/compositor.h"
#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "stages/track/landmark_detector.h"

namespace retarget {
namespace fs = std::filesystem;

Rig LoadRigWithDetector(const std::string& folder, PhotoPixels pixels, DetectorFuture detector) {
  auto shared = std::make_shared<DetectorFuture>(std::move(detector));
  RigLoadOptions options;
  options.pixels = pixels;
  options.detector = [shared](const cv::Mat& image) {  // loaded only when a photo needs it
    if (!shared->valid()) *shared = LoadLandmarkDetectorAsync();
    return shared->get()->DetectLargest(image);
  };
  return LoadRig(folder, options);
}

std::vector<double> ParseExpressionWeights(const std::string& spec,
                                           const std::vector<std::string>& expressions) {
  if (spec.empty()) return CompleteWeights({}, expressions);
  std::vector<std::pair<std::string, double>> named;
  std::stringstream in(spec);
  std::string item;
  while (std::getline(in, item, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw ConfigError("--expression " + spec + ": expected name=weight, e.g. smile=0.7");
    const std::string name = item.substr(0, eq);
    double w = 0;
    if (!yaml_scalar::ParseReal(YAML::Node(item.substr(eq + 1)), &w) || w < -1.0 || w > 2.0)
      throw ConfigError("--expression " + spec + ": the weight of '" + name +
                        "' must be a number from -1 to 2");
    named.emplace_back(name, w);
  }
  try {
    return CompleteWeights(named, expressions);
  } catch (const RunError& e) {
    throw ConfigError("--expression " + spec + ": " + e.what());
  }
}

void LogRigWarnings(const Rig& rig, const RigModel& model, spdlog::logger& log) {
  for (const auto& n : rig.notes) log.info("{}: {}", rig.folder, n);
  for (const auto& w : rig.warnings) log.warn("{}: {}", rig.folder, w);
  for (const auto& w : model.warnings) log.warn("{}: {}", rig.folder, w);
}

namespace {

// A still: the image written, the face's points and orientation, the face as drawn.
struct Still {
  cv::Mat image;
  Points points;
  Orientation orientation;
  SynthesizedFace face;
};

// The canvas for angles: as asked, else the rig's median photo size.
cv::Size CanvasFor(const RenderRequest& request, const Rig& rig) {
  if (request.size.area() > 0) return request.size;
  std::vector<int> w, h;
  for (const auto& p : rig.photos) w.push_back(p.size.width), h.push_back(p.size.height);
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
  return {w[w.size() / 2], h[h.size() / 2]};
}

// The face at the asked angles, centred on the canvas. PNG keeps the face alone (alpha = the
// face); other formats get a grey ground.
Still RenderAtAngles(const RenderRequest& request, const Rig& rig, const RigModel& model,
                     const FaceSynthesizer& synthesizer, const std::vector<double>& weights) {
  if (!HasHeadAngles(model.orientation_source))
    throw ConfigError(rig.yaml_path() +
                      ": rendering at --yaw/--pitch/--roll needs head angles, which two distinct "
                      "poses of a custom scheme do not fix: add a photo in a third pose or "
                      "control_points (render by --reference works with these two)");
  Still still;
  const cv::Size canvas = CanvasFor(request, rig);
  still.points = synthesizer.PointsAt(*request.angles, weights, model.median_scale, {0, 0});
  std::vector<cv::Point2f> as_float(still.points.begin(), still.points.end());
  const cv::Rect2f box = cv::boundingRect(as_float);
  const cv::Point2d shift(canvas.width / 2.0 - (box.x + box.width / 2.0),
                          canvas.height / 2.0 - (box.y + box.height / 2.0));
  for (auto& p : still.points) p += shift;
  still.orientation = OrientHead(rig, model, still.points, weights);
  still.face = synthesizer.Render(UniformShape(still.points, weights), canvas, still.orientation);
  const bool alpha = fs::path(request.output).extension() == ".png";
  still.image =
      cv::Mat(canvas, alpha ? CV_8UC4 : CV_8UC3, alpha ? cv::Scalar::all(0) : cv::Scalar::all(128));
  if (!still.face.roi.empty()) {
    cv::Mat pixels = still.face.bgr;
    if (alpha) {
      std::vector<cv::Mat> channels;
      cv::split(pixels, channels);
      channels.push_back(still.face.mask);
      cv::merge(channels, pixels);
    }
    pixels.copyTo(still.image(still.face.roi), still.face.mask);
  }
  return still;
}

// The face composited onto the reference photo, at the pose of its points.
Still RenderOntoReference(const RenderRequest& request, const Rig& rig, const RigModel& model,
                          const FaceSynthesizer& synthesizer, const std::vector<double>& weights,
                          int origin) {
  Still still;
  still.image = ReadImageFile(request.reference);
  if (still.image.empty())
    throw RunError(request.reference + (fs::exists(request.reference)
                                            ? ": cannot be read as an image"
                                            : ": no such file"));
  const Points reference = ReadPts(request.reference_points, origin);
  if (static_cast<int>(reference.size()) != rig.n_points)
    throw RunError(
        fmt::format("{}: {} points where the rig has {} (write -1 -1 for points not marked)",
                    request.reference_points, reference.size(), rig.n_points));
  if (CountKnown(reference) < 4)
    throw RunError(request.reference_points + ": " + std::to_string(CountKnown(reference)) +
                   " known points; at least 4 are needed");
  try {
    still.points = synthesizer.PointsFor(reference, weights);
  } catch (const RunError& e) {
    throw RunError(request.reference_points + ": " + e.what());
  }
  still.orientation = OrientHead(rig, model, still.points, weights);
  still.face = synthesizer.Render(UniformShape(still.points, weights), still.image.size(),
                                  still.orientation);
  CompositeFace(still.image, still.face, reference, LayoutOf(rig), request.config.composite);
  return still;
}

}  // namespace

void RunRender(const RenderRequest& request) {
  auto log = StageLogger("render");
  // Refuse an existing output before the slow parts.
  CheckDestination(request.output, request.overwrite);
  const Rig rig = LoadRigWithDetector(request.rig_folder);
  const RigModel model = PrepareRig(rig);
  LogRigWarnings(rig, model, *log);
  const std::vector<double> weights = ParseExpressionWeights(request.expression, rig.expressions);
  // Point files here are in the rig's convention unless told otherwise.
  const int origin = request.points_origin >= 0 ? request.points_origin : rig.points_origin;
  log->debug("points files read and written with pixel centres at {} ({})", origin,
             request.points_origin >= 0 ? "--points-origin" : "the rig's points_origin");
  const FaceSynthesizer synthesizer(rig, model, request.config.synthesize);

  const Still still = request.angles
                          ? RenderAtAngles(request, rig, model, synthesizer, weights)
                          : RenderOntoReference(request, rig, model, synthesizer, weights, origin);
  const HeadAngles& got = still.orientation.angles;
  if (request.angles)
    log->info("rendered at yaw {:.1f}, pitch {:.1f}, roll {:.1f} (asked {:.1f}, {:.1f}, {:.1f})",
              got.yaw_deg, got.pitch_deg, got.roll_deg, request.angles->yaw_deg,
              request.angles->pitch_deg, request.angles->roll_deg);
  else
    log->info("reference pose: yaw {:.1f}, pitch {:.1f}, roll {:.1f}", got.yaw_deg, got.pitch_deg,
              got.roll_deg);
  if (const std::string nothing = NothingDrawn(still.face); !nothing.empty())
    throw RunError("nothing was drawn: " + nothing);
  std::vector<std::string> sources;
  for (const auto& s : still.face.sources)
    sources.push_back(fmt::format("{} {:.2f}", rig.photos[s.photo].file, s.weight));
  log->info("texture from {}; {} triangles drawn, {} turned away", Join(sources, ", "),
            still.face.drawn, still.face.culled);
  if (!request.points_out.empty()) {
    CheckDestination(request.points_out, request.overwrite);
    WritePts(request.points_out, still.points, origin);
  }
  WriteImageSafely(request.output, still.image, request.overwrite);
}

void RunRigCheck(const std::string& folder, const std::string& preview, bool overwrite) {
  const Rig rig = LoadRigWithDetector(folder);
  const RigModel model = PrepareRig(rig);
  fmt::print("rig {}: {} photos, {} expressions ({}), {} points ({}), {} triangles{}\n", folder,
             rig.photos.size(), rig.expressions.size(), Join(rig.expressions, ", "), rig.n_points,
             rig.scheme == PointScheme::kIbug68 ? "ibug68" : "custom", rig.triangles.size(),
             rig.auto_triangles ? " (auto)" : "");
  fmt::print("head angles from {}; reprojection error {:.2f} px on the rigid points\n",
             ToString(model.orientation_source), model.reprojection_px);
  fmt::print("supports: render by reference points, the video job{}\n",
             HasHeadAngles(model.orientation_source)
                 ? ", render at angles, telling frames turned beyond the rig's photos"
                 : "; not render at angles nor telling frames turned beyond the rig's photos, "
                   "which need a third pose or control_points (the angles below are assumed)");
  fmt::print("{:<28} {:<12} {:>7} {:>7} {:>7}\n", "photo", "expression", "yaw", "pitch", "roll");
  double yaw_min = 1e9, yaw_max = -1e9, pitch_min = 1e9, pitch_max = -1e9;
  for (size_t i = 0; i < rig.photos.size(); ++i) {
    const HeadAngles& a = model.angles[i];
    fmt::print("{:<28} {:<12} {:>7.1f} {:>7.1f} {:>7.1f}{}\n", rig.photos[i].file,
               rig.expressions[rig.photos[i].expression], a.yaw_deg, a.pitch_deg, a.roll_deg,
               rig.photos[i].points_detected ? "  (points detected)" : "");
    yaw_min = std::min(yaw_min, a.yaw_deg), yaw_max = std::max(yaw_max, a.yaw_deg);
    pitch_min = std::min(pitch_min, a.pitch_deg), pitch_max = std::max(pitch_max, a.pitch_deg);
  }
  fmt::print("poses span yaw {:.0f} to {:.0f}, pitch {:.0f} to {:.0f} degrees\n", yaw_min, yaw_max,
             pitch_min, pitch_max);
  for (const auto& n : rig.notes) fmt::print("note: {}\n", n);
  for (const auto& w : rig.warnings) fmt::print("warning: {}\n", w);
  for (const auto& w : model.warnings) fmt::print("warning: {}\n", w);
  if (preview.empty()) return;
  // Contact sheet: one row per expression, its photos with points, mesh and angles.
  const int cell_h = 320;
  std::vector<cv::Mat> rows;
  int width = 0;
  for (size_t e = 0; e < rig.expressions.size(); ++e) {
    std::vector<cv::Mat> cells;
    for (int i : rig.PhotosOf(static_cast<int>(e))) {
      const RigPhoto& photo = rig.photos[i];
      const double s = double(cell_h) / photo.image.rows;
      cv::Mat cell;
      cv::resize(photo.image, cell, {}, s, s, cv::INTER_AREA);
      for (const auto& t : rig.triangles)
        for (int j = 0; j < 3; ++j)
          cv::line(cell, photo.points[t[j]] * s, photo.points[t[(j + 1) % 3]] * s, {80, 200, 80}, 1,
                   cv::LINE_AA);
      for (int k = 0; k < rig.n_points; ++k) {
        const bool rigid = std::count(rig.rigid_points.begin(), rig.rigid_points.end(), k) > 0;
        cv::circle(cell, photo.points[k] * s, 2,
                   rigid ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 200, 0), -1, cv::LINE_AA);
      }
      const HeadAngles& a = model.angles[i];
      const std::string label = fmt::format("{} y{:+.0f} p{:+.0f} r{:+.0f}", rig.expressions[e],
                                            a.yaw_deg, a.pitch_deg, a.roll_deg);
      cv::putText(cell, label, {6, cell_h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 3,
                  cv::LINE_AA);
      cv::putText(cell, label, {6, cell_h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                  cv::LINE_AA);
      cells.push_back(cell);
    }
    cv::Mat row;
    cv::hconcat(cells, row);
    width = std::max(width, row.cols);
    rows.push_back(row);
  }
  for (auto& row : rows)
    if (row.cols < width)
      cv::copyMakeBorder(row, row, 0, 0, 0, width - row.cols, cv::BORDER_CONSTANT, 0);
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  WriteImageSafely(preview, sheet, overwrite);
  fmt::print("contact sheet: {}\n", preview);
}

void RunRigLandmarks(const std::string& folder) {
  const Rig rig = LoadRigWithDetector(folder, PhotoPixels::kSizesOnly);
  int written = 0;
  for (const auto& photo : rig.photos) {
    if (!photo.points_detected) continue;
    const std::string path = rig.folder + "/" + photo.points_file;
    WritePts(path, photo.points, rig.points_origin);
    fmt::print("{}: 68 points detected, written to {}\n", photo.file, photo.points_file);
    ++written;
  }
  if (written == 0) fmt::print("{}: every photo has its points already\n", folder);
}

}  // namespace retarget
