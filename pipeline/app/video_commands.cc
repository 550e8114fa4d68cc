#include "pipeline/app/video_commands.h"

#include <fmt/format.h>

#include <filesystem>

#include "pipeline/app/debug_video.h"
#include "pipeline/app/job.h"
#include "pipeline/app/pose_plot.h"
#include "pipeline/app/report.h"
#include "pipeline/app/rig_commands.h"
#include "pipeline/error.h"
#include "pipeline/logging.h"
#include "pipeline/progress.h"
#include "pipeline/safe_output.h"
#include "stages/composite/composite_stage.h"
#include "stages/decode/decode_stage.h"
#include "stages/fit/fit_stage.h"
#include "stages/orient/orient_stage.h"
#include "stages/rig/factorization.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/synthesize_stage.h"
#include "stages/track/track_stage.h"

namespace retarget {
namespace fs = std::filesystem;

RunSummary RunRetargetJob(const RetargetRequest& request, std::string* output) {
  auto log = StageLogger("rig");
  JobRequest job;
  job.input = request.input;
  job.output = request.output.empty() ? DefaultOutputPath(request.input) : request.output;
  job.overwrite = request.overwrite;
  job.quiet = request.quiet;
  job.config = request.config;
  *output = job.output;
  std::error_code ec;
  if (!fs::exists(request.input, ec)) throw RunError(request.input + ": no such file");
  // Every output is checked before the slow set-up (rig, models).
  CheckDestination(job.output, request.overwrite);
  for (const std::string* extra : {&request.report, &request.debug_video, &request.plot})
    if (!extra->empty()) CheckDestination(*extra, request.overwrite);

  // The landmark models load meanwhile, when the built-in tracker is used.
  DetectorFuture detector;
  if (request.track_file.empty() && request.track_dir.empty())
    detector = LoadLandmarkDetectorAsync();
  // The rig, prepared once before frame 0; the stages hold references to it.
  const auto rig = std::make_shared<Rig>(LoadRigWithDetector(request.rig_folder, true, detector));
  const auto model = std::make_shared<RigModel>(PrepareRig(*rig));
  for (const auto& w : rig->warnings) log->warn("{}: {}", rig->folder, w);
  for (const auto& w : model->warnings) log->warn("{}: {}", rig->folder, w);
  const auto synthesizer =
      std::make_shared<FaceSynthesizer>(*rig, *model, request.config.synthesize);
  log->info("{}: {} photos, {} expressions, angles from {}", rig->folder, rig->photos.size(),
            rig->expressions.size(), ToString(model->orientation_source));

  std::unique_ptr<TrackReader> imported;
  if (!request.track_file.empty()) imported = OpenTrack(request.track_file, request.points_origin);
  if (!request.track_dir.empty()) imported = OpenTrack(request.track_dir, request.points_origin);
  std::unique_ptr<ExpressionTrack> expressions;
  if (!request.expression_track.empty())
    expressions = std::make_unique<ExpressionTrack>(request.expression_track, rig->expressions);

  job.stages.push_back(std::make_unique<TrackStage>(request.config.track, rig->n_points,
                                                    std::move(imported), detector));
  job.stages.push_back(std::make_unique<FitStage>(*rig, *model, request.config.fit,
                                                  request.config.track.on_lost,
                                                  request.neutral_frame, std::move(expressions)));
  job.stages.push_back(std::make_unique<OrientStage>(*rig, *model));
  job.stages.push_back(std::make_unique<SynthesizeStage>(*synthesizer));
  if (!request.debug_video.empty()) job.stages.push_back(std::make_unique<KeepOriginalStage>());
  job.stages.push_back(
      std::make_unique<CompositeStage>(request.config.composite, FaceOutline(*rig)));

  if (!request.debug_video.empty())
    job.stages.push_back(
        std::make_unique<DebugVideoStage>(request.debug_video, request.overwrite, *rig));
  std::shared_ptr<ReportWriter> report;
  if (!request.report.empty())
    report = std::make_shared<ReportWriter>(request.report, request.overwrite, *rig);
  std::shared_ptr<PosePlot> plot;
  if (!request.plot.empty()) plot = std::make_shared<PosePlot>(rig->expressions);
  job.on_frame = [report, plot](const Frame& f, const StreamInfo& s) {
    if (report) report->Write(f, s);
    if (plot) plot->Add(f, s);
  };
  job.on_success = [report, plot, request] {
    if (report) report->Commit();
    if (plot) WriteImageSafely(request.plot, plot->Draw(), request.overwrite);
  };
  // The rig objects must outlive the runner inside RunJob: they are held here.
  return RunJob(std::move(job));
}

namespace {

// A sink stage that writes the tracker's JSON lines (points, confidence, head angles).
class TrackWriterStage : public FrameStage {
 public:
  TrackWriterStage(std::string path, bool overwrite)
      : path_(std::move(path)), overwrite_(overwrite) {}
  std::string_view name() const override { return "write"; }
  Contract contract() const override { return {{SlotOf<TrackResult>()}, {}}; }
  void open(const StreamInfo&, StageContext&) override {
    out_ = std::make_unique<SafeLineFile>(path_, overwrite_);
  }
  void process(Frame& frame, StageContext&) override {
    const TrackResult& track = frame.Get<TrackResult>();
    if (!track.found) return;
    TrackedFace face;
    face.frame = frame.index;
    face.points = track.points;
    face.confidence = track.confidence;
    if (track.points.size() == 68) {
      try {
        face.angles = AnglesFromRotation(FitOrthoCamera(Ibug68MeanFace(), face.points).rotation);
      } catch (const RunError&) {
      }
    }
    out_->WriteLine(FormatTrackLine(face));
  }
  StageSummary close(StageContext&) override {
    out_->Commit();
    return {};
  }

 private:
  std::string path_;
  bool overwrite_;
  std::unique_ptr<SafeLineFile> out_;
};

}  // namespace

RunSummary RunTrackJob(const TrackRequest& request) {
  std::error_code ec;
  CheckDestination(request.output, request.overwrite);
  int n_points = 68;
  if (!request.rig_folder.empty())
    n_points = LoadRigWithDetector(request.rig_folder, false).n_points;
  std::vector<std::unique_ptr<FrameStage>> stages;
  stages.push_back(std::make_unique<TrackStage>(request.config.track, n_points, nullptr));
  stages.push_back(std::make_unique<TrackWriterStage>(request.output, request.overwrite));
  Runner runner(std::make_unique<DecodeSource>(request.input, request.config.decode),
                std::move(stages), request.config.run);
  const StreamInfo& stream = runner.Open();
  Progress progress(stream.frames_expected);
  int64_t done = 0;
  RunSummary summary;
  try {
    summary = runner.Run(StopRequested(), [&](const Frame&) { progress.Update(++done); });
  } catch (...) {
    progress.Finish();
    throw;
  }
  progress.Finish();
  return summary;
}

}  // namespace retarget
