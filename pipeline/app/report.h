// The per-frame report: JSON lines, one per output frame, in frame order, flushed as they
// are written, to a temporary file that is renamed into place at the end.
#pragma once

#include <string>

#include "pipeline/frame.h"
#include "pipeline/media.h"
#include "pipeline/safe_output.h"
#include "stages/fit/expression_transfer.h"
#include "stages/rig/rig.h"

namespace retarget {

class ReportWriter {
 public:
  // `first_line_extra`: a JSON member ("\"neutral\": {...}") the first line carries.
  ReportWriter(const std::string& path, bool overwrite, const Rig& rig,
               std::string first_line_extra = "");
  void Write(const Frame& frame, const StreamInfo& stream);
  void Commit();

 private:
  SafeLineFile out_;
  const Rig& rig_;
  FaceLayout layout_;
  std::string first_line_extra_;
};

// One report line (no newline).
std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig,
                             const FaceLayout& layout);

// What the performer's rest was taken from, as a report member: "\"neutral\": {\"frames\":
// 412, \"mouth\": 123, ...}" (the frame each region's rest looks like), or {"frame": N}
// for --neutral-frame; empty when there is none (absolute mode, expression tracks).
std::string NeutralJson(const PerformerNeutral& neutral, const FaceLayout& layout);

}  // namespace retarget
