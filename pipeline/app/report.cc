#include "pipeline/app/report.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>

#include "pipeline/error.h"
#include "stages/face/face_results.h"

namespace retarget {

namespace {

std::string Number(double v, int digits) {
  if (!std::isfinite(v)) return "null";
  return fmt::format("{:.{}f}", v, digits);
}

// A JSON string, escaped (names come from the user's rig).
std::string Quoted(const std::string& text) { return nlohmann::json(text).dump(); }

// {"neutral": 0.62, "smile": 0.38}
std::string Weights(const std::vector<double>& weights, const std::vector<std::string>& names) {
  std::string out = "{";
  for (size_t e = 0; e < weights.size() && e < names.size(); ++e)
    out += fmt::format("{}{}: {}", e ? ", " : "", Quoted(names[e]), Number(weights[e], 3));
  return out + "}";
}

}  // namespace

std::string NeutralJson(const PerformerNeutral& neutral, const FaceLayout& layout) {
  if (neutral.empty()) return "";
  if (neutral.given_frame >= 0)
    return fmt::format("\"neutral\": {{\"frame\": {}}}", neutral.given_frame);
  std::string out = fmt::format("\"neutral\": {{\"frames\": {}", neutral.frames);
  for (size_t r = 0; r < layout.regions.size(); ++r)
    out += fmt::format(", {}: {}", Quoted(layout.regions[r]), neutral.region_frames[r]);
  return out + "}";
}

std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig,
                             const FaceLayout& layout) {
  std::string out = fmt::format(
      "{{\"frame\": {}, \"pts\": {}, \"time_s\": {}, \"status\": \"{}\"", frame.index, frame.pts,
      Number(double(frame.pts) * stream.time_base.value(), 4), ToString(frame.status));
  const FitResult* fit = frame.Find<FitResult>();
  if (fit && fit->ok && frame.status != FrameStatus::kPassthrough) {
    out += ", \"points\": [";
    for (size_t k = 0; k < fit->points.size(); ++k)
      out += fmt::format("{}[{}, {}]", k ? ", " : "", Number(fit->points[k].x, 2),
                         Number(fit->points[k].y, 2));
    out += "]";
    const Orientation* orientation = frame.Find<Orientation>();
    if (orientation && orientation->ok)
      out += fmt::format(
          ", \"yaw\": {}, \"pitch\": {}, \"roll\": {}", Number(orientation->angles.yaw_deg, 1),
          Number(orientation->angles.pitch_deg, 1), Number(orientation->angles.roll_deg, 1));
    out += ", \"expression\": " + Weights(fit->weights, rig.expressions);
    if (fit->region_weights.size() > 1) {
      out += ", \"regions\": {";
      for (size_t r = 0; r < fit->region_weights.size(); ++r)
        out += fmt::format("{}{}: {}", r ? ", " : "", Quoted(layout.regions[r]),
                           Weights(fit->region_weights[r], rig.expressions));
      out += "}";
    }
    out += fmt::format(", \"motion_px\": {}", Number(fit->motion_px, 2));
    out += fmt::format(", \"residual_px\": {}", Number(fit->residual_px, 2));
    if (const SynthesizedFace* face = frame.Find<SynthesizedFace>(); face && !face->roi.empty()) {
      out += ", \"outline\": [";
      for (size_t i = 0; i < face->outline.size(); ++i) {
        const cv::Point2d& p = face->points[face->outline[i]];
        out += fmt::format("{}[{}, {}]", i ? ", " : "", Number(p.x, 1), Number(p.y, 1));
      }
      out += "]";
    }
    out += ", \"sources\": {";
    if (const SynthesizedFace* face = frame.Find<SynthesizedFace>())
      for (size_t i = 0; i < face->sources.size(); ++i)
        out +=
            fmt::format("{}{}: {}", i ? ", " : "", Quoted(rig.photos[face->sources[i].photo].file),
                        Number(face->sources[i].weight, 3));
    out += "}";
  }
  out += ", \"stage_ms\": {";
  for (size_t i = 0; i < frame.stage_ms.size(); ++i)
    out += fmt::format("{}\"{}\": {}", i ? ", " : "", frame.stage_ms[i].first,
                       Number(frame.stage_ms[i].second, 2));
  return out + "}}";
}

ReportWriter::ReportWriter(const std::string& path, bool overwrite, const Rig& rig,
                           std::string first_line_extra)
    : out_(path, overwrite),
      rig_(rig),
      layout_(LayoutOf(rig)),
      first_line_extra_(std::move(first_line_extra)) {}

void ReportWriter::Write(const Frame& frame, const StreamInfo& stream) {
  std::string line = FormatReportLine(frame, stream, rig_, layout_);
  if (!first_line_extra_.empty()) {
    line.insert(line.size() - 1, ", " + first_line_extra_);
    first_line_extra_.clear();
  }
  out_.WriteLine(line);
}

void ReportWriter::Commit() { out_.Commit(); }

}  // namespace retarget
