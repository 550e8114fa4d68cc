#include "app/video_commands.h"

#include <fmt/format.h>

#include <filesystem>

#include <malloc.h>

#include "app/debug_video.h"
#include "app/job.h"
#include "app/rig_commands.h"
#include "app/segments.h"
#include "app/side_outputs.h"
#include "base/error.h"
#include "base/safe_output.h"
#include "base/text.h"
#include "media/video_reader.h"
#include "pipeline/logging.h"
#include "pipeline/progress.h"
#include "stages/composite/composite_stage.h"
#include "stages/decode/decode_stage.h"
#include "stages/fit/fit_stage.h"
#include "stages/fit/point_completion.h"
#include "stages/orient/orient_stage.h"
#include "stages/rig/factorization.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/synthesize_stage.h"
#include "stages/track/track_backfill.h"
#include "stages/track/track_stage.h"

namespace retarget {
namespace fs = std::filesystem;

namespace {

// The performer's rest needs the whole clip: the imported track read through, or the clip
// tracked first. Either is kept and drives the run, so the rest and the frames it is
// measured against are the same points: the tracker's readings depend on what it has
// followed (a mouth held a little wider after a smile), and a rest from another pass over
// the clip differs from the run's by as much as a faint expression.
std::vector<TrackedFace> WholeTrack(const RetargetRequest& request, int n_points,
                                    DetectorFuture detector, TrackReader* imported) {
  std::vector<TrackedFace> faces;
  if (imported) {
    while (auto face = imported->Next()) faces.push_back(std::move(*face));
    return faces;
  }
  StageLogger("track")->info("first pass: the clip tracked for the performer's rest");
  // Each face as a track file keeps it, so that a run on `retarget track`'s file (a plan's
  // segments) is this run, frame for frame.
  std::vector<std::unique_ptr<FrameStage>> outputs;
  outputs.push_back(std::make_unique<TrackedFacesStage>([&](const TrackedFace& face) {
    faces.push_back(ParseTrackLine(FormatTrackLine(face), "the first pass"));
  }));
  RunTrackPass(request.input, request.config, n_points, std::move(detector), std::move(outputs),
               request.stream);
  return faces;
}

std::unique_ptr<TrackReader> OpenImportedTrack(const RetargetRequest& request) {
  if (!request.track_file.empty()) return OpenTrack(request.track_file, request.points_origin);
  if (!request.track_dir.empty()) return OpenTrack(request.track_dir, request.points_origin);
  return nullptr;
}

// An imported track whose faces give only some of the rig's points (the paper marks nine):
// the others predicted from the rig (stages/fit/point_completion.h), so that the rest, the
// fit and the compositor's outline all see whole faces.
class CompletedTrack : public TrackReader {
 public:
  CompletedTrack(std::unique_ptr<TrackReader> track, const Rig& rig, const RigModel& model)
      : track_(std::move(track)), completion_(rig, model) {}
  std::optional<TrackedFace> ForFrame(int64_t frame) override {
    return Completed(track_->ForFrame(frame));
  }
  std::optional<TrackedFace> Next() override { return Completed(track_->Next()); }
  int points() const override { return track_->points(); }
  std::string source() const override { return track_->source(); }

 private:
  std::optional<TrackedFace> Completed(std::optional<TrackedFace> face) {
    if (!face) return face;
    const CompletedPoints c = completion_.Complete(face->points, face->trust);
    if (!c.ok || c.predicted == 0) return face;
    if (!said_)
      StageLogger("track")->info(
          "{}: frame {} gives {} of the rig's {} points; the others are predicted from the "
          "rig's 3-D shapes and expressions fitted to them",
          track_->source(), face->frame, face->points.size() - size_t(c.predicted),
          face->points.size());
    said_ = true;
    face->points = c.points;
    face->trust = c.trust;
    return face;
  }
  std::unique_ptr<TrackReader> track_;
  PointCompletion completion_;
  bool said_ = false;
};

// The performer's rest from the whole track: estimated, or the named frame's face.
PerformerNeutral NeutralOf(const Rig& rig, const RigModel& model,
                           const std::vector<TrackedFace>& faces, std::optional<int64_t> named) {
  std::vector<int64_t> frames;
  std::vector<Points> images;
  for (const auto& face : faces)
    if (static_cast<int>(face.points.size()) == rig.n_points)
      frames.push_back(face.frame), images.push_back(face.points);
  PerformerNeutral neutral = PerformerRest(rig, model, frames, images, named);
  if (named && neutral.empty())
    throw ConfigError(
        fmt::format("--neutral-frame {}: no face that can be fitted in that frame", *named));
  const FaceLayout layout = LayoutOf(rig);
  std::vector<cv::Point2d> gazes;
  for (const auto& face : faces) {
    double confidence = 0;
    const auto gaze = FaceGaze(face.irises, face.points, layout, &confidence);
    if (gaze && confidence >= kSureGaze) gazes.push_back(*gaze);
  }
  if (!neutral.empty()) neutral.gaze = RestGaze(gazes);
  return neutral;
}

// A range of frames checked against the clip before any slow work: one that starts at or past
// its end is refused (nothing would be written), one that ends past it is clipped to it, and
// said. The count is the container's; where it states none, its duration at its rate, which
// may be a frame off (then only a start clearly past the end is refused).
void CheckRangeInClip(const std::string& input, FrameRange* range) {
  if (range->unit != FrameRange::Unit::kFrames || range->whole()) return;
  const StreamInfo stream = VideoReader(input, {}).info();
  const bool stated = stream.frames_expected > 0;
  const double rate = stream.frame_rate.value();
  const int64_t frames = stated ? stream.frames_expected
                         : stream.duration_s > 0 && rate > 0
                             ? std::llround(stream.duration_s * rate)
                             : 0;
  if (frames <= 0) return;
  const std::string given = "--range " + range->ToString();
  if (range->begin >= double(frames) + (stated ? 0.0 : 1.0 + 0.01 * double(frames)))
    throw ConfigError(fmt::format("{}: the clip has {}{} frames (0-{})", given,
                                  stated ? "" : "about ", frames, frames - 1));
  if (stated && range->end > double(frames)) {
    range->end = double(frames);
    StageLogger("range")->info("{} ends past the clip's {} frames: frames {}-{} are written", given,
                               frames, int64_t(range->begin), frames - 1);
  }
}

// Where relative mode's rest comes from for this input: auto is clip for a file, online
// for a live run; a live run has no whole clip to look at first (ConfigError).
RestSource RestSourceOf(const RetargetRequest& request) {
  const RestSource asked = request.config.fit.rest;
  const bool live = request.stream.live;
  if (asked == RestSource::kClip && live)
    throw ConfigError(request.stream.live_file
                          ? "fit.rest: clip looks at the whole clip first; --live reads it once "
                            "(use fit.rest: online)"
                          : request.input +
                                ": a live input is read once; its rest is found online "
                                "(fit.rest: online), not from the whole clip");
  if (asked == RestSource::kAuto) return live ? RestSource::kOnline : RestSource::kClip;
  return asked;
}

// What a live run cannot do, refused before anything slow.
void CheckLiveRequest(const RetargetRequest& request) {
  if (!request.stream.live) return;
  auto refuse = [&](const std::string& what) {
    throw ConfigError(fmt::format("{} needs a file read twice; {} is live", what, request.input));
  };
  if (!request.range.whole()) refuse("--range");
  if (request.neutral_frame) refuse("--neutral-frame");
  if (request.output.empty())
    throw ConfigError(request.input + ": a live input needs -o (a file, a stream or a device)");
}

}  // namespace

RunSummary RunTrackPass(const std::string& input, const Config& config, int n_points,
                        DetectorFuture detector, std::vector<std::unique_ptr<FrameStage>> outputs,
                        const StreamOptions& stream) {
  std::vector<std::unique_ptr<FrameStage>> stages;
  stages.push_back(std::make_unique<TrackStage>(config.track, n_points, nullptr,
                                                std::move(detector), Backfill::kFollowBack));
  for (auto& output : outputs) stages.push_back(std::move(output));
  Runner runner(std::make_unique<DecodeSource>(input, DecodeOptionsOf(config, stream)),
                std::move(stages), config.run);
  const RunSummary summary = RunWithProgress(runner);
  // The counts (the main job's track stage warns, once, of what it finds in the track).
  for (const auto& [stage, stage_summary] : summary.stages) {
    std::vector<std::string> counts;
    for (const auto& [what, n] : stage_summary.counts)
      counts.push_back(fmt::format("{} {}", what, n));
    if (!counts.empty()) StageLogger(stage)->info("{}", Join(counts, ", "));
  }
  return summary;
}

RunSummary RunRetargetJob(const RetargetRequest& given, std::string* output) {
  RetargetRequest request = given;
  request.stream.Resolve(request.input);
  CheckLiveRequest(request);
  auto log = StageLogger("rig");
  JobRequest job;
  job.input = request.input;
  job.output = request.output.empty() ? DefaultOutputPath(request.input) : request.output;
  job.stream = request.stream;
  job.overwrite = request.overwrite;
  job.quiet = request.quiet;
  job.config = request.config;
  job.config.encode.tags = request.tags;
  job.range = request.range;
  if (!request.stream.live) CheckRangeInClip(request.input, &job.range);
  if (!job.range.whole()) {
    job.range.warm_up_frames = request.warm_up_frames;
    job.config.encode.audio = AudioMode::kNone;  // a segment: the join muxes the input's audio
  }
  *output = job.output;
  // Every output is checked before the slow set-up (rig, models).
  std::vector<std::string> outputs = {job.output};
  for (const std::string* extra : {&request.report, &request.debug_video, &request.plot})
    if (!extra->empty()) outputs.push_back(*extra);
  CheckVideoOutput(job.output, request.stream.output_format);
  CheckJobFiles(request.input, outputs, request.overwrite, request.stream.output_format);

  // The landmark models load meanwhile, when the built-in tracker is used.
  std::unique_ptr<TrackReader> track = OpenImportedTrack(request);
  DetectorFuture detector;
  if (!track) detector = LoadLandmarkDetectorAsync();
  // The rig, prepared once before frame 0; the stages hold references to it.
  const auto rig =
      std::make_shared<Rig>(LoadRigWithDetector(request.rig_folder, PhotoPixels::kKept, detector));
  const auto model = std::make_shared<RigModel>(PrepareRig(*rig));
  LogRigWarnings(*rig, *model, *log);
  const auto synthesizer =
      std::make_shared<FaceSynthesizer>(*rig, *model, request.config.synthesize);
  log->info("{}: {} photos, {} expressions, angles from {}", rig->folder, rig->photos.size(),
            rig->expressions.size(), ToString(model->orientation_source));
  const FaceLayout layout = LayoutOf(*rig);
  if (track) track = std::make_unique<CompletedTrack>(std::move(track), *rig, *model);

  std::unique_ptr<ExpressionTrack> expressions;
  if (!request.expression_track.empty())
    expressions = std::make_unique<ExpressionTrack>(request.expression_track, rig->expressions,
                                                    layout.regions);
  // Relative mode measures the performer's motion from their own rest, found in the whole
  // clip first, or online as the frames come.
  PerformerNeutral neutral;
  std::unique_ptr<OnlineRest> online;
  const bool relative = request.config.fit.mode == FitMode::kRelative && !expressions;
  const RestSource rest = RestSourceOf(request);
  if (relative && rest == RestSource::kOnline && !request.neutral_frame) {
    online = std::make_unique<OnlineRest>(OnlineRestFor(*rig, *model));
  } else if (relative) {
    const bool imported = track != nullptr;
    std::vector<TrackedFace> faces = WholeTrack(request, rig->n_points, detector, track.get());
    neutral = NeutralOf(*rig, *model, faces, request.neutral_frame);
    if (job.range.unit == FrameRange::Unit::kFrames && !job.range.whole())
      job.range.warm_up_frames =
          WarmUpFrames(faces, static_cast<int64_t>(job.range.begin), request.warm_up_frames);
    track = TrackInMemory(std::move(faces), imported ? "the track file" : "the first pass");
    // The run reads that track: the landmark model (its mapping, ~65 MB resident) is done
    // with, and what the first pass freed goes back to the system rather than adding to the
    // run's peak.
    detector = {};
    malloc_trim(0);
  }

  if (job.range.unit == FrameRange::Unit::kFrames && !job.range.whole())
    job.range.start = KeyFrameAtOrBefore(
        request.key_frames, static_cast<int64_t>(job.range.begin) - job.range.warm_up_frames);
  job.stages.push_back(std::make_unique<TrackStage>(request.config.track, rig->n_points,
                                                    std::move(track), detector));
  // Live: every model is loaded before the input is opened, so the first frame waits for
  // nothing.
  if (request.stream.live && detector.valid()) detector.wait();
  const bool rest_online = online != nullptr;
  job.stages.push_back(std::make_unique<FitStage>(*rig, *model, request.config.fit,
                                                  request.config.track.on_lost, neutral,
                                                  std::move(expressions), std::move(online)));
  job.stages.push_back(std::make_unique<OrientStage>(*rig, *model));
  job.stages.push_back(std::make_unique<SynthesizeStage>(*synthesizer));
  if (!request.debug_video.empty()) job.stages.push_back(std::make_unique<KeepOriginalStage>());
  job.stages.push_back(std::make_unique<CompositeStage>(request.config.composite, layout));

  if (!request.debug_video.empty())
    job.side_outputs.push_back(
        std::make_unique<DebugVideoStage>(request.debug_video, request.overwrite, *rig));
  if (!request.report.empty())
    job.side_outputs.push_back(std::make_unique<ReportStage>(
        request.report, request.overwrite, *rig,
        rest_online ? Json{{"online", true}} : NeutralJson(neutral, layout)));
  if (!request.plot.empty())
    job.side_outputs.push_back(
        std::make_unique<PlotStage>(request.plot, request.overwrite, rig->expressions));
  // The rig objects must outlive the runner inside RunJob: they are held here.
  return RunJob(std::move(job));
}

RunSummary RunTrackJob(const TrackRequest& request) {
  CheckDestination(request.output, request.overwrite);
  int n_points = 68;
  if (!request.rig_folder.empty())
    n_points = LoadRigWithDetector(request.rig_folder, PhotoPixels::kSizesOnly).n_points;
  SafeLineFile out(request.output, request.overwrite);
  std::vector<std::unique_ptr<FrameStage>> outputs;
  outputs.push_back(std::make_unique<TrackedFacesStage>(
      [&](const TrackedFace& face) { out.WriteLine(FormatTrackLine(face)); },
      [&] { out.Commit(); }));
  if (request.frame_times)
    outputs.push_back(std::make_unique<FrameTimesStage>(request.frame_times));
  return RunTrackPass(request.input, request.config, n_points, {}, std::move(outputs));
}

}  // namespace retarget
