// A whole run as the command line asks for it: decode -> [stages] -> encode into a safe
// output, with the progress line, the end summary and the output committed only when the
// run succeeded.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "app/config.h"
#include "pipeline/runner.h"

namespace retarget {

// What the input and the output are beyond their names (media_url.h), and whether the run is
// live: read once as it comes, frames dropped rather than falling behind, a stop request
// ending it cleanly.
struct StreamOptions {
  std::string input_format;                          // --input-format (v4l2, mpegts)
  std::map<std::string, std::string> input_options;  // --input-option key=value
  std::string output_format;                         // --output-format (mpegts, nut, v4l2)
  bool live_file = false;       // --live: a file read as if live, at its own frame rate
  double input_timeout_s = 10;  // --input-timeout: a live input silent this long has stalled
  bool live = false;            // the run is live (Resolve)
  // Decides `live` from the input: one FFmpeg cannot read twice, or --live.
  void Resolve(const std::string& input);
};

struct JobRequest {
  std::string input;
  std::string output;
  StreamOptions stream;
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
// The video output has a muxer (by --output-format or its extension): RunError otherwise.
void CheckVideoOutput(const std::string& output, const std::string& output_format);

// Streams and devices (not local files) are left to FFmpeg; `output_format` is the first
// output's.
void CheckJobFiles(const std::string& input, const std::vector<std::string>& outputs,
                   bool overwrite, const std::string& output_format = "");

// The decoder's options for the input: its format and FFmpeg options, and when live the
// stop request and stall timeout that break off its reads, and the pace of a --live file.
DecodeOptions DecodeOptionsOf(const Config& config, const StreamOptions& stream);

// Runs the job; RunError/ConfigError/Interrupted on failure (nothing is left behind then).
RunSummary RunJob(JobRequest request);

// Opens and runs `runner` with the progress line, then commits its outputs: the part every
// command that runs over a video shares.
RunSummary RunWithProgress(Runner& runner);

// The one-line end summary, e.g. "250 frames (250 ok) in 8.1 s, 30.9 fps -> out.mp4".
std::string SummaryLine(const RunSummary& summary, const std::string& output);

}  // namespace retarget
