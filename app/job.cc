#include "app/job.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "base/error.h"
#include "base/safe_output.h"
#include "base/text.h"
#include "framework/logging.h"
#include "framework/progress.h"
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
  return fmt::format("{} frames ({}){} in {:.1f} s, {:.1f} fps; ms/frame: {} -> {}", summary.frames,
                     Join(statuses, ", "), warm_up, summary.wall_s, fps, Join(stage_ms, ", "),
                     output);
}

void CheckJobFiles(const std::string& input, const std::vector<std::string>& outputs,
                   bool overwrite) {
  std::error_code ec;
  if (!fs::exists(input, ec)) throw RunError(input + ": no such file");
  for (const std::string& output : outputs) {
    if (fs::exists(output, ec) && fs::equivalent(input, output, ec))
      throw RunError(output + ": is the input; choose another output");
    CheckDestination(output, overwrite);
  }
}

RunSummary RunWithProgress(Runner& runner) {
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

RunSummary RunJob(JobRequest request) {
  CheckJobFiles(request.input, {request.output}, request.overwrite);
  std::vector<std::unique_ptr<FrameStage>> stages = std::move(request.stages);
  stages.push_back(
      std::make_unique<EncodeStage>(request.output, request.overwrite, request.config.encode));
  for (auto& side : request.side_outputs) stages.push_back(std::move(side));
  // Where every stage asks for the pixels it reads, the decoder converts no more of each
  // frame to BGR than they ask for.
  DecodeOptions decode = request.config.decode;
  decode.colour_on_demand = std::none_of(
      stages.begin(), stages.end(), [](const auto& stage) { return stage->reads_whole_image(); });
  Runner runner(std::make_unique<DecodeSource>(request.input, decode), std::move(stages),
                request.config.run);
  runner.Restrict(request.range);
  const RunSummary summary = RunWithProgress(runner);
  // What the stages have to say, once, at the end (their counts go to the summary line).
  for (const auto& [stage, stage_summary] : summary.stages)
    for (const auto& w : stage_summary.warnings) StageLogger(stage)->warn("{}", w);
  return summary;
}

}  // namespace retarget
