#include "pipeline/app/report.h"

#include <fmt/format.h>

#include <cmath>

#include "pipeline/error.h"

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
  const bool has_face = frame.fit.ok && frame.status != FrameStatus::kPassthrough;
  if (has_face) {
    out += ", \"points\": [";
    for (size_t k = 0; k < frame.fit.points.size(); ++k)
      out += fmt::format("{}[{}, {}]", k ? ", " : "", Number(frame.fit.points[k].x, 2),
                         Number(frame.fit.points[k].y, 2));
    out += "]";
    if (frame.orientation.ok)
      out += fmt::format(
          ", \"yaw\": {}, \"pitch\": {}, \"roll\": {}", Number(frame.orientation.yaw_deg, 1),
          Number(frame.orientation.pitch_deg, 1), Number(frame.orientation.roll_deg, 1));
    out += ", \"expression\": {";
    for (size_t e = 0; e < frame.fit.weights.size(); ++e)
      out += fmt::format("{}\"{}\": {}", e ? ", " : "", rig.expressions[e],
                         Number(frame.fit.weights[e], 3));
    out += fmt::format("}}, \"residual_px\": {}", Number(frame.fit.residual_px, 2));
    out += ", \"sources\": {";
    for (size_t i = 0; i < frame.face.sources.size(); ++i)
      out +=
          fmt::format("{}\"{}\": {}", i ? ", " : "", rig.photos[frame.face.sources[i].first].file,
                      Number(frame.face.sources[i].second, 3));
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
