// A whole run as the command line asks for it: decode -> [stages] -> encode into a safe
// output, with the progress line, the end summary and the output committed only when the
// run succeeded.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/config.h"
#include "framework/runner.h"

namespace retarget {

struct JobRequest {
  std::string input;
  std::string output;
  bool overwrite = false;
  bool quiet = false;  // no progress line, no summary
  Config config;
  FrameRange range;                                 // the frames written (all by default)
  std::vector<std::unique_ptr<FrameStage>> stages;  // between decode and encode
  // After encode: the side outputs (side_outputs.h), committed after the video.
  std::vector<std::unique_ptr<FrameStage>> side_outputs;
};

// "<folder>/<stem>.retargeted.mp4" beside the input.
std::string DefaultOutputPath(const std::string& input);

// Before any slow work: the input exists and is not the output, and every output may be
// written (RunError, ConfigError).
void CheckJobFiles(const std::string& input, const std::vector<std::string>& outputs,
                   bool overwrite);

// Runs the job; RunError/ConfigError/Interrupted on failure (nothing is left behind then).
RunSummary RunJob(JobRequest request);

// Opens and runs `runner` with the progress line, then commits its outputs: the part every
// command that runs over a video shares.
RunSummary RunWithProgress(Runner& runner);

// The one-line end summary, e.g. "250 frames (250 ok) in 8.1 s, 30.9 fps -> out.mp4".
std::string SummaryLine(const RunSummary& summary, const std::string& output);

}  // namespace retarget
