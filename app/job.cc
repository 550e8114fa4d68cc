#include "app/job.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "base/error.h"
#include "base/safe_output.h"
#include "base/text.h"
#include "media/media_url.h"
#include "pipeline/logging.h"
#include "pipeline/progress.h"
#include "stages/decode/decode_stage.h"
#include "stages/encode/encode_stage.h"

namespace retarget {
namespace fs = std::filesystem;

std::string DefaultOutputPath(const std::string& input) {
  const fs::path in(input);
  return (in.parent_path() / (in.stem().string() + ".retargeted.mp4")).string();
}

std::string SummaryLine(const RunSummary& summary, const std::string& output) {
  std::vector<std::string> statuses;
  for (size_t i = 0; i < summary.status_counts.size(); ++i)
    if (summary.status_counts[i])
      statuses.push_back(
          fmt::format("{} {}", summary.status_counts[i], ToString(static_cast<FrameStatus>(i))));
  const double fps = summary.wall_s > 0 ? double(summary.frames) / summary.wall_s : 0;
  std::vector<std::string> stage_ms;
  for (const auto& t : summary.timings)
    stage_ms.push_back(fmt::format("{} {:.1f}", t.name, t.mean_ms()));
  const std::string warm_up =
      summary.warm_up_frames ? fmt::format(" after {} warm-up", summary.warm_up_frames) : "";
  const LatencyFigures& latency = summary.latency;
  const std::string live =
      latency.frames
          ? fmt::format(", {} dropped, latency median {:.3f} s, p95 {:.3f} s{}", summary.dropped,
                        latency.median_s, latency.p95_s, summary.stopped ? ", stopped" : "")
          : "";
  return fmt::format("{} frames ({}){} in {:.1f} s, {:.1f} fps{}; ms/frame: {} -> {}",
                     summary.frames, Join(statuses, ", "), warm_up, summary.wall_s, fps, live,
                     Join(stage_ms, ", "), output);
}

void StreamOptions::Resolve(const std::string& input) {
  live = live_file || IsLiveInput({input, input_format, input_options});
}

void CheckVideoOutput(const std::string& output, const std::string& output_format) {
  if (const std::string problem = OutputFormatProblem(output, output_format); !problem.empty())
    throw RunError(problem);
}

void CheckJobFiles(const std::string& input, const std::vector<std::string>& outputs,
                   bool overwrite, const std::string& output_format) {
  std::error_code ec;
  const bool file = IsLocalFile({input, {}, {}});
  if (file && !fs::exists(input, ec)) throw RunError(input + ": no such file");
  for (size_t i = 0; i < outputs.size(); ++i) {
    const std::string& output = outputs[i];
    if (!IsLocalOutput(output, i == 0 ? output_format : "")) continue;  // a stream or a device
    if (file && fs::exists(output, ec) && fs::equivalent(input, output, ec))
      throw RunError(output + ": is the input; choose another output");
    CheckDestination(output, overwrite);
  }
}

namespace {

// A live run's status line in place of the progress bar, and its latency figures.
RunSummary RunLive(Runner& runner) {
  runner.Open();
  LiveStatus status;
  RunSummary summary;
  try {
    summary = runner.Run(StopRequested(), [&](const Frame& frame) { status.Update(frame); });
  } catch (...) {
    status.Finish();
    throw;
  }
  status.Finish();
  runner.Commit();
  summary.latency = status.latency();
  return summary;
}

}  // namespace

RunSummary RunWithProgress(Runner& runner) {
  if (runner.live()) return RunLive(runner);
  const StreamInfo& stream = runner.Open();
  const FrameRange& range = runner.range();
  int64_t expected = stream.frames_expected;
  if (range.unit == FrameRange::Unit::kFrames && !range.whole()) {
    double end = expected > 0 ? std::min(double(expected), range.end) : range.end;
    expected = std::isinf(end) ? 0 : std::max<int64_t>(0, int64_t(end - range.begin));
  }
  Progress progress(expected);
  int64_t done = 0;
  RunSummary summary;
  try {
    summary = runner.Run(StopRequested(), [&](const Frame&) { progress.Update(++done); });
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
  runner.Commit();
  return summary;
}

DecodeOptions DecodeOptionsOf(const Config& config, const StreamOptions& stream) {
  DecodeOptions decode = config.decode;
  decode.format = stream.input_format;
  decode.format_options = stream.input_options;
  if (stream.live) {
    // A stream's frame rate from its first frames, not 20 (FFmpeg's default): the frames read
    // while probing come out at once, late.
    if (!stream.live_file) decode.format_options.emplace("fpsprobesize", "3");
    decode.cancel = &StopRequested();
    decode.stall_timeout_s = stream.input_timeout_s;
    decode.paced = stream.live_file;
  }
  return decode;
}

RunSummary RunJob(JobRequest request) {
  request.stream.Resolve(request.input);
  CheckVideoOutput(request.output, request.stream.output_format);
  CheckJobFiles(request.input, {request.output}, request.overwrite, request.stream.output_format);
  std::vector<std::unique_ptr<FrameStage>> stages = std::move(request.stages);
  EncodeOptions encode = request.config.encode;
  encode.format = request.stream.output_format;
  encode.zero_latency =
      request.stream.live || !IsLocalOutput(request.output, request.stream.output_format);
  // A live input's sound comes through its one reader.
  std::shared_ptr<LivePackets> live_audio;
  if (request.stream.live && !request.stream.live_file && encode.audio != AudioMode::kNone)
    live_audio = encode.live_audio = std::make_shared<LivePackets>();
  stages.push_back(std::make_unique<EncodeStage>(request.output, request.overwrite, encode));
  for (auto& side : request.side_outputs) stages.push_back(std::move(side));
  // Where every stage asks for the pixels it reads, the decoder converts no more of each
  // frame to BGR than they ask for.
  DecodeOptions decode = DecodeOptionsOf(request.config, request.stream);
  decode.live_audio = live_audio;
  decode.colour_on_demand = std::none_of(
      stages.begin(), stages.end(), [](const auto& stage) { return stage->reads_whole_image(); });
  RunOptions run = request.config.run;
  run.live = request.stream.live;
  Runner runner(std::make_unique<DecodeSource>(request.input, decode), std::move(stages), run);
  runner.Restrict(request.range);
  const RunSummary summary = RunWithProgress(runner);
  // What the stages have to say, once, at the end (their counts go to the summary line).
  for (const auto& [stage, stage_summary] : summary.stages)
    for (const auto& w : stage_summary.warnings) StageLogger(stage)->warn("{}", w);
  return summary;
}

}  // namespace retarget
