// The per-frame report (SPEC section 5): JSON lines, one per output frame, in frame order,
// flushed as they are written, to a temporary file that is renamed into place at the end.
#pragma once

#include <string>

#include "pipeline/frame.h"
#include "pipeline/media.h"
#include "pipeline/safe_output.h"
#include "stages/rig/rig.h"

namespace retarget {

class ReportWriter {
 public:
  ReportWriter(const std::string& path, bool overwrite, const Rig& rig);
  void Write(const Frame& frame, const StreamInfo& stream);
  void Commit();

 private:
  SafeLineFile out_;
  const Rig& rig_;
};

// One report line (no newline).
std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig);

}  // namespace retarget
