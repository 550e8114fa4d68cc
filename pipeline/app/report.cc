#include "pipeline/app/report.h"

#include <fmt/format.h>

#include <cmath>

#include "pipeline/error.h"
#include "stages/face/face_results.h"

namespace retarget {

namespace {
std::string Number(double v, int digits) {
  if (!std::isfinite(v)) return "null";
  return fmt::format("{:.{}f}", v, digits);
}
}  // namespace

std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig) {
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
    out += ", \"expression\": {";
    for (size_t e = 0; e < fit->weights.size(); ++e)
      out += fmt::format("{}\"{}\": {}", e ? ", " : "", rig.expressions[e],
                         Number(fit->weights[e], 3));
    out += fmt::format("}}, \"residual_px\": {}", Number(fit->residual_px, 2));
    out += ", \"sources\": {";
    if (const SynthesizedFace* face = frame.Find<SynthesizedFace>())
      for (size_t i = 0; i < face->sources.size(); ++i)
        out += fmt::format("{}\"{}\": {}", i ? ", " : "", rig.photos[face->sources[i].photo].file,
                           Number(face->sources[i].weight, 3));
    out += "}";
  }
  out += ", \"stage_ms\": {";
  for (size_t i = 0; i < frame.stage_ms.size(); ++i)
    out += fmt::format("{}\"{}\": {}", i ? ", " : "", frame.stage_ms[i].first,
                       Number(frame.stage_ms[i].second, 2));
  return out + "}}";
}

ReportWriter::ReportWriter(const std::string& path, bool overwrite, const Rig& rig)
    : out_(path, overwrite), rig_(rig) {}

void ReportWriter::Write(const Frame& frame, const StreamInfo& stream) {
  out_.WriteLine(FormatReportLine(frame, stream, rig_));
}

void ReportWriter::Commit() { out_.Commit(); }

}  // namespace retarget
