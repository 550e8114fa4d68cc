// The per-frame report: JSON lines, one per output frame, in frame order, flushed as they
// are written, to a temporary file that is renamed into place at the end.
#pragma once

#include <string>

#include "base/json.h"
#include "base/safe_output.h"
#include "base/stream_info.h"
#include "pipeline/frame.h"
#include "stages/fit/expression_transfer.h"
#include "stages/rig/rig.h"

namespace retarget {

class ReportWriter {
 public:
  // `neutral`: the performer's rest (NeutralJson), carried by the first line.
  ReportWriter(const std::string& path, bool overwrite, const Rig& rig, Json neutral = nullptr);
  void Write(const Frame& frame, const StreamInfo& stream);
  void Commit();

 private:
  SafeLineFile out_;
  const Rig& rig_;
  FaceLayout layout_;
  Json neutral_;
};

// One report line (no newline); `neutral`, when not null, as its "neutral" member.
std::string FormatReportLine(const Frame& frame, const StreamInfo& stream, const Rig& rig,
                             const FaceLayout& layout, const Json& neutral = nullptr);

// What the performer's rest was taken from, the report's "neutral": {"frames": 412, "mouth":
// 123, ...} (the frame each region's rest looks like), or {"frame": N} for --neutral-frame;
// null when there is none (absolute mode, expression tracks).
Json NeutralJson(const PerformerNeutral& neutral, const FaceLayout& layout);

}  // namespace retarget
