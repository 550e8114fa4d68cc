// A whole run as the command line asks for it: decode -> [stages] -> encode into a safe
// output, with the progress line, the end summary and the output committed only when the
// run succeeded.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/app/config.h"
#include "pipeline/runner.h"

namespace retarget {

struct JobRequest {
  std::string input;
  std::string output;
  bool overwrite = false;
  bool quiet = false;  // no progress line, no summary
  Config config;
  std::vector<std::unique_ptr<FrameStage>> stages;  // between decode and encode
  // Called for every finished frame, in order (the report).
  std::function<void(const Frame&, const StreamInfo&)> on_frame;
  // Called after the video is in place (commits the report).
  std::function<void()> on_success;
};

// "<folder>/<stem>.retargeted.mp4" beside the input.
std::string DefaultOutputPath(const std::string& input);

// Runs the job; RunError/ConfigError/Interrupted on failure (nothing is left behind then).
RunSummary RunJob(JobRequest request);

// The one-line end summary, e.g. "250 frames (250 ok) in 8.1 s, 30.9 fps -> out.mp4".
std::string SummaryLine(const RunSummary& summary, const std::string& output);

}  // namespace retarget
