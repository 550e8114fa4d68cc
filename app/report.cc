#include "app/report.h"

#include "base/error.h"
#include "face/face_results.h"

namespace retarget {

namespace {

// {"neutral": 0.62, "smile": 0.38}
Json Weights(const std::vector<double>& weights, const std::vector<std::string>& names) {
  Json out = Json::object();
  for (size_t e = 0; e < weights.size() && e < names.size(); ++e)
    out[names[e]] = Rounded(weights[e], 3);
  return out;
}

Json PointList(const Points& points, const std::vector<int>& which, int digits) {
  Json out = Json::array();
  for (int k : which) out.push_back({Rounded(points[k].x, digits), Rounded(points[k].y, digits)});
  return out;
}

std::vector<int> AllOf(const Points& points) {
  std::vector<int> all(points.size());
  for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
  return all;
}

// What the face stages found of a frame that was not passed through.
void AddFace(const Frame& frame, const FitResult& fit, const Rig& rig, const FaceLayout& layout,
             Json& line) {
  line["points"] = PointList(fit.points, AllOf(fit.points), 2);
  if (const Orientation* orientation = frame.Find<Orientation>(); orientation && orientation->ok) {
    line["yaw"] = Rounded(orientation->angles.yaw_deg, 1);
    line["pitch"] = Rounded(orientation->angles.pitch_deg, 1);
    line["roll"] = Rounded(orientation->angles.roll_deg, 1);
  }
  line["expression"] = Weights(fit.weights, rig.expressions);
  if (fit.region_weights.size() > 1) {
    Json regions = Json::object();
    for (size_t r = 0; r < fit.region_weights.size(); ++r)
      regions[layout.regions[r]] = Weights(fit.region_weights[r], rig.expressions);
    line["regions"] = regions;
  }
  if (fit.gaze) line["gaze"] = {Rounded(fit.gaze->x, 3), Rounded(fit.gaze->y, 3)};
  if (!fit.cut_motion.empty()) line["cut_motion"] = fit.cut_motion;
  line["motion_px"] = Rounded(fit.motion_px, 2);
  line["residual_px"] = Rounded(fit.residual_px, 2);
  const SynthesizedFace* face = frame.Find<SynthesizedFace>();
  if (face && !face->roi.empty()) line["outline"] = PointList(face->points, face->outline, 1);
  Json sources = Json::object();
  if (face)
    for (const auto& source : face->sources)
      sources[rig.photos[source.photo].file] = Rounded(source.weight, 3);
  line["sources"] = sources;
}

}  // namespace

Json NeutralJson(const PerformerNeutral& neutral, const FaceLayout& layout) {
  if (neutral.empty()) return nullptr;
  if (neutral.given_frame >= 0) return {{"frame", neutral.given_frame}};
  Json out = {{"frames", neutral.frames}};
  for (size_t r = 0; r < layout.regions.size(); ++r)
    out[layout.regions[r]] = neutral.region_frames[r];
  return out;
}

std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig,
                             const FaceLayout& layout, const Json& neutral) {
  Json line = {{"frame", frame.index},
               {"pts", frame.pts},
               {"time_s", Rounded(double(frame.pts) * stream.time_base.value(), 4)},
               {"status", ToString(frame.status)}};
  const FitResult* fit = frame.Find<FitResult>();
  if (fit && fit->ok && frame.status != FrameStatus::kPassthrough)
    AddFace(frame, *fit, rig, layout, line);
  Json stage_ms = Json::object();
  for (const auto& [stage, ms] : frame.stage_ms) stage_ms[stage] = Rounded(ms, 2);
  line["stage_ms"] = stage_ms;
  if (!neutral.is_null()) line["neutral"] = neutral;
  return Line(line);
}

ReportWriter::ReportWriter(const std::string& path, bool overwrite, const Rig& rig, Json neutral)
    : out_(path, overwrite), rig_(rig), layout_(LayoutOf(rig)), neutral_(std::move(neutral)) {}

void ReportWriter::Write(const Frame& frame, const StreamInfo& stream) {
  out_.WriteLine(FormatReportLine(frame, stream, rig_, layout_, neutral_));
  neutral_ = nullptr;  // the first line carries it
}

void ReportWriter::Commit() { out_.Commit(); }

}  // namespace retarget
