#include "pipeline/app/job.h"

#include <fmt/format.h>

#include <filesystem>

#include "pipeline/error.h"
#include "pipeline/logging.h"
#include "pipeline/progress.h"
#include "pipeline/safe_output.h"
#include "pipeline/text.h"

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
  return fmt::format("{} frames ({}) in {:.1f} s, {:.1f} fps; ms/frame: {} -> {}", summary.frames,
                     Join(statuses, ", "), summary.wall_s, fps, Join(stage_ms, ", "), output);
}

RunSummary RunJob(JobRequest request) {
  std::error_code ec;
  if (!fs::exists(request.input, ec)) throw RunError(request.input + ": no such file");
  if (fs::exists(request.output, ec) && fs::equivalent(request.input, request.output, ec))
    throw RunError(request.output + ": is the input; choose another output");
  CheckDestination(request.output, request.overwrite);

  auto source = std::make_unique<DecodeSource>(request.input, request.config.decode);
  auto encode =
      std::make_unique<EncodeStage>(request.output, request.overwrite, request.config.encode);
  EncodeStage* encoder = encode.get();
  std::vector<std::unique_ptr<FrameStage>> stages = std::move(request.stages);
  stages.push_back(std::move(encode));
  Runner runner(std::move(source), std::move(stages), request.config.run);
  const StreamInfo& stream = runner.Open();

  Progress progress(stream.frames_expected);
  int64_t done = 0;
  const std::atomic<bool>& cancel = StopRequested();
  RunSummary summary;
  try {
    summary = runner.Run(cancel, [&](const Frame& frame) {
      if (request.on_frame) request.on_frame(frame, stream);
      progress.Update(++done);
    });
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
  // What the stages have to say, once, at the end (their counts go to the summary line).
  for (const auto& [stage, stage_summary] : summary.stages)
    for (const auto& w : stage_summary.warnings) StageLogger(stage)->warn("{}", w);
  encoder->Commit();
  if (request.on_success) request.on_success();
  return summary;
}

}  // namespace retarget
