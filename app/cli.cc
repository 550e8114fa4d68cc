#include "app/cli.h"

#include <fmt/format.h>

#include <unistd.h>
#include <CLI/CLI.hpp>
#include <limits>

#include <cstdio>
#include <functional>
#include <iostream>
#include <memory>

#include "app/batch.h"
#include "app/config.h"
#include "app/job.h"
#include "app/libav_log.h"
#include "app/rig_commands.h"
#include "app/segments.h"
#include "app/version.h"
#include "app/video_commands.h"
#include "base/error.h"
#include "base/safe_output.h"
#include "pipeline/logging.h"

namespace retarget {
namespace {

// The options every command sees: the top level's.
struct GlobalArgs {
  bool quiet = false;
  int verbose = 0;
  bool print_config = false;
  std::string config_file;
  std::vector<std::string> sets;
};

// --config FILE and repeatable --set section.key=value.
void AddConfigOptions(CLI::App* cmd, std::string& file, std::vector<std::string>& sets) {
  cmd->add_option("--config", file, "stage configuration YAML");
  cmd->add_option("--set", sets, "override one configuration key: section.key=value")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

// A command's own --config and --set, over the top level's: its --config replaces the top
// level's, its --set overrides follow the top level's.
struct CommandConfigArgs {
  std::string file;
  std::vector<std::string> sets;

  void Add(CLI::App* cmd) { AddConfigOptions(cmd, file, sets); }
  Config Load(const GlobalArgs& global) const {
    std::vector<std::string> all = global.sets;
    all.insert(all.end(), sets.begin(), sets.end());
    return LoadConfig(file.empty() ? global.config_file : file, all);
  }
};

void PrintSummary(const GlobalArgs& global, const RunSummary& summary, const std::string& output) {
  if (!global.quiet) fmt::print(stderr, "retarget: {}\n", SummaryLine(summary, output));
}

void LogEffectiveConfig(Config& config) {
  StageLogger("config")->debug("effective configuration:\n{}", ConfigYaml(config));
}

// One command of the table: Define adds its options under `parent` and returns the CLI11
// app whose parsing selects it; Run carries it out and returns the exit code.
class Command {
 public:
  virtual ~Command() = default;
  virtual CLI::App* Define(CLI::App& parent) = 0;
  virtual int Run(const GlobalArgs& global) = 0;
  // Whether the command line chose this command.
  virtual bool Chosen(const CLI::App& defined) const { return defined.parsed(); }
};

// What a job reads beside the video and the rig, and its segments' warm-up: the main job's
// options, and a plan's for its segments.
void AddJobInputOptions(CLI::App* cmd, RetargetRequest& job, int64_t& neutral_frame) {
  CLI::Option* track_file =
      cmd->add_option("--track-file", job.track_file,
                      "points instead of the built-in tracker: JSON lines or an OpenFace CSV");
  cmd->add_option("--track-dir", job.track_dir, "points from a folder of per-frame .pts (300-VW)")
      ->excludes(track_file);
  cmd->add_option("--points-origin", job.points_origin,
                  "first pixel centre of --track-dir .pts files: 1 (300-VW, default) or 0")
      ->check(CLI::Range(0, 1));
  cmd->add_option("--expression-track", job.expression_track,
                  "impose expression weights from keyframes (YAML)");
  cmd->add_option(
      "--neutral-frame", neutral_frame,
      "the performer's neutral frame for fit.mode relative (default: the first with a face)");
  cmd->add_option("--warm-up", job.warm_up_frames,
                  "frames before a range (a segment) run for the stages' state, not written "
                  "(default 60)")
      ->check(CLI::Range(0, 100000));
}

// What the input and output are beyond their names, and live reading (docs/command-line.md,
// "Live").
void AddStreamOptions(CLI::App* cmd, StreamOptions& stream) {
  cmd->add_option("--input-format", stream.input_format,
                  "FFmpeg's input format or device for --input (v4l2, mpegts; default: guessed)");
  cmd->add_option_function<std::vector<std::string>>(
         "--input-option",
         [&stream](const std::vector<std::string>& pairs) {
           for (const std::string& pair : pairs) {
             const size_t eq = pair.find('=');
             if (eq == 0 || eq == std::string::npos)
               throw ConfigError("--input-option " + pair +
                                 ": give key=value (video_size=1280x720)");
             stream.input_options[pair.substr(0, eq)] = pair.substr(eq + 1);
           }
         },
         "an FFmpeg option of the input, key=value (video_size, framerate, input_format, listen); "
         "repeatable")
      ->take_all();
  cmd->add_option("--output-format", stream.output_format,
                  "FFmpeg's muxer or device for -o (mpegts, flv, nut, matroska, v4l2; default: by "
                  "the file's extension)");
  cmd->add_flag("--live", stream.live_file,
                "read a file as a live input: at its own frame rate, once, the rest found online, "
                "frames dropped rather than falling behind");
  cmd->add_option("--input-timeout", stream.input_timeout_s,
                  "seconds a live input may deliver nothing before the job ends (default 10)")
      ->check(CLI::Range(0.1, 86400.0));
}

// The main job: retarget --input ref.mp4 --rig subject/ (options on the top level).
class RetargetCommand : public Command {
 public:
  CLI::App* Define(CLI::App& app) override {
    app.add_option("-i,--input", job_.input,
                   "the reference video (the performer): a file, a stream URL (udp://, tcp://, "
                   "srt://, rtmp://, rtsp://), - for standard input, or a device");
    app.add_option("--rig", job_.rig_folder, "the subject's rig folder");
    app.add_option("-o,--output", job_.output,
                   "the output video (default <input>.retargeted.mp4): a file, a stream URL, - "
                   "for standard output, or a device");
    AddStreamOptions(&app, job_.stream);
    app.add_option("--report", job_.report, "write a JSON line per frame (docs/report.md)");
    app.add_option("--debug-video", job_.debug_video,
                   "also write a 2x2 video: tracked points, synthesized face and mesh, blending "
                   "sources, composite");
    app.add_option("--plot", job_.plot,
                   "draw yaw/pitch/roll and expression weights over time (.png)");
    AddJobInputOptions(&app, job_, neutral_frame_);
    app.add_flag("--overwrite", job_.overwrite, "replace existing output files");
    app.add_option("--range", range_,
                   "write only frames A:B (from A, before B; 12.5s:30s in seconds), video only: "
                   "a segment to join");
    app.add_option("--plan", plan_, "run a segment of a plan (retarget plan)");
    app.add_option("--segment", segment_, "the plan's segment to run (0-based)");
    return &app;
  }
  bool Chosen(const CLI::App&) const override {
    return !job_.input.empty() || !job_.rig_folder.empty() || !plan_.empty() || !segment_.empty();
  }
  int Run(const GlobalArgs& global) override {
    if (!plan_.empty() || !segment_.empty()) return RunPlanSegment(global);
    if (job_.input.empty()) throw ConfigError("--input is required (the reference video)");
    if (job_.rig_folder.empty()) throw ConfigError("--rig is required (the subject's rig folder)");
    job_.config = LoadConfig(global.config_file, global.sets);
    LogEffectiveConfig(job_.config);
    if (neutral_frame_ >= 0) job_.neutral_frame = neutral_frame_;
    if (!range_.empty()) job_.range = ParseFrameRange(range_);
    job_.quiet = global.quiet;
    std::string output;
    PrintSummary(global, RunRetargetJob(job_, &output), output);
    return 0;
  }

 private:
  // --plan plan.json --segment K: everything else comes from the plan.
  int RunPlanSegment(const GlobalArgs& global) {
    if (plan_.empty() || segment_.empty())
      throw ConfigError("--plan and --segment go together (retarget --plan plan.json --segment K)");
    const int segment = SegmentIndex(segment_);
    if (!job_.input.empty() || !job_.rig_folder.empty() || !range_.empty() ||
        !global.config_file.empty() || !global.sets.empty())
      throw ConfigError(
          "--plan takes the input, rig, range and options from the plan; give "
          "only --segment (and -q/-v)");
    const std::string line = RunSegment(ReadPlan(plan_), segment, global.quiet);
    if (!global.quiet) fmt::print(stderr, "retarget: {}\n", line);
    return 0;
  }

  RetargetRequest job_;
  int64_t neutral_frame_ = -1;
  // A segment's index as given: a whole number from 0, or ConfigError naming it.
  static int SegmentIndex(const std::string& text) {
    size_t used = 0;
    long long index = -1;
    try {
      index = std::stoll(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || text.empty())
      throw ConfigError(fmt::format("--segment {}: a segment is a whole number from 0", text));
    if (index < 0)
      throw ConfigError(fmt::format("--segment {}: segments are numbered from 0", text));
    if (index > std::numeric_limits<int>::max())
      throw ConfigError(fmt::format("--segment {}: no plan has that many segments", text));
    return static_cast<int>(index);
  }

  std::string range_, plan_, segment_;
};

// retarget plan: the clip cut into segments for a job engine (app/segments.h).
class PlanCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand(
        "plan", "cut a video into segments that a job engine runs by index (then retarget join)");
    cmd->add_option("-i,--input", plan_.job.input, "the reference video")->required();
    cmd->add_option("--rig", plan_.job.rig_folder, "the subject's rig folder")->required();
    cmd->add_option("-o,--output", plan_.plan_path, "the plan to write (.json)")->required();
    CLI::Option* count = cmd->add_option("--segments", plan_.segments, "this many segments")
                             ->check(CLI::Range(1, 100000));
    cmd->add_option("--segment-seconds", plan_.segment_seconds, "segments of about this long")
        ->check(CLI::PositiveNumber)
        ->excludes(count);
    cmd->add_option("--segment-dir", plan_.segment_dir,
                    "where segments go (default: beside the plan)");
    AddJobInputOptions(cmd, plan_.job, neutral_frame_);
    cmd->add_flag("--overwrite", plan_.job.overwrite, "replace an existing plan and track");
    config_.Add(cmd);
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    plan_.job.config = config_.Load(global);
    plan_.job.quiet = global.quiet;
    if (neutral_frame_ >= 0) plan_.job.neutral_frame = neutral_frame_;
    const SegmentPlan plan = MakePlan(plan_);
    if (!global.quiet)
      fmt::print(stderr, "retarget: {} frames in {} segments -> {}\n", plan.frames,
                 plan.segments.size(), plan.path);
    return 0;
  }

 private:
  PlanRequest plan_;
  int64_t neutral_frame_ = -1;
  CommandConfigArgs config_;
};

// retarget batch jobs.csv [--row K | --status]: a job list (app/batch.h).
class BatchCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand(
        "batch", "run a job list (CSV or YAML of input, rig, output), all rows or one");
    cmd->add_option("list", batch_.list, "the job list (.csv, .yaml)")->required();
    CLI::Option* row = cmd->add_option("--row", batch_.row, "run only this row (0-based)")
                           ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--status", batch_.status_only, "print what is done, run nothing")->excludes(row);
    cmd->add_flag("--overwrite", batch_.overwrite, "redo outputs this batch did not make");
    config_.Add(cmd);
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    batch_.config = config_.Load(global);
    batch_.quiet = global.quiet;
    return RunBatch(batch_);
  }

 private:
  BatchRequest batch_;
  CommandConfigArgs config_;
};

// retarget join plan.json -o out.mp4: the plan's segments by stream copy, the input's audio.
class JoinCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand(
        "join", "join a plan's segments by stream copy, with the input's audio");
    cmd->add_option("plan", plan_, "the plan (retarget plan)")->required();
    cmd->add_option("-o,--output", output_, "the joined video")->required();
    cmd->add_flag("--overwrite", overwrite_, "replace an existing output file");
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    const SegmentPlan plan = ReadPlan(plan_);
    JoinPlan(plan, output_, overwrite_);
    if (!global.quiet)
      fmt::print(stderr, "retarget: {} segments joined, {} frames -> {}\n", plan.segments.size(),
                 plan.frames, output_);
    return 0;
  }

 private:
  std::string plan_, output_;
  bool overwrite_ = false;
};

// Copies a video through decode and encode only: the frame-exact video path without the
// face stages (tests, benchmarks, checking an input). Not listed in --help.
class TranscodeCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand("transcode", "decode and encode only")->group("");
    cmd->add_option("-i,--input", input_, "the reference video")->required();
    cmd->add_option("-o,--output", output_, "the output video (.mp4, .mkv, .mov)");
    config_.Add(cmd);
    cmd->add_flag("--overwrite", overwrite_, "replace an existing output file");
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    JobRequest job;
    job.config = config_.Load(global);
    LogEffectiveConfig(job.config);
    job.input = input_;
    job.output = output_.empty() ? DefaultOutputPath(input_) : output_;
    job.overwrite = overwrite_;
    job.quiet = global.quiet;
    const std::string output = job.output;
    PrintSummary(global, RunJob(std::move(job)), output);
    return 0;
  }

 private:
  std::string input_, output_;
  bool overwrite_ = false;
  CommandConfigArgs config_;
};

// "WxH" within 16..16384 each way.
cv::Size ParseCanvasSize(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 ||
      h < 16 || w > 16384 || h > 16384)
    throw ConfigError("--size " + text + ": expected WxH from 16x16 to 16384x16384");
  return {w, h};
}

// retarget render: the subject as a still, at angles or at a reference photo's pose.
class RenderCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand(
        "render", "render the subject as a still: at angles, or onto a reference photo");
    cmd->add_option("--rig", render_.rig_folder, "the subject's rig folder")->required();
    angle_options_ = {cmd->add_option("--yaw", yaw_, "degrees, positive: nose to image right"),
                      cmd->add_option("--pitch", pitch_, "degrees, positive: chin up"),
                      cmd->add_option("--roll", roll_, "degrees, positive: clockwise")};
    reference_ =
        cmd->add_option("--reference", render_.reference, "a photo to render onto, at its pose");
    reference_points_ = cmd->add_option(
        "--reference-points", render_.reference_points,
        "the reference photo's points (.pts, the rig's markup, -1 -1 where unknown; 4 or more)");
    cmd->add_option("--points-origin", render_.points_origin,
                    "coordinate of the first pixel's centre in .pts files read and written "
                    "here: 0 or 1 (default: the rig's points_origin)")
        ->check(CLI::Range(0, 1));
    cmd->add_option("--expression", render_.expression,
                    "expression weights, e.g. smile=0.7,neutral=0.3 (default: the first)");
    cmd->add_option("--size", size_, "canvas WxH for angles (default: the rig's photos)");
    cmd->add_option("-o,--output", render_.output, "the image to write (.png keeps alpha)")
        ->required();
    cmd->add_option("--points-out", render_.points_out, "also write the face's points (.pts)");
    cmd->add_flag("--overwrite", render_.overwrite, "replace existing files");
    config_.Add(cmd);
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    bool by_angles = false;
    for (const CLI::Option* o : angle_options_) by_angles = by_angles || o->count();
    const bool by_reference = reference_->count() || reference_points_->count();
    if (by_angles == by_reference)
      throw ConfigError(
          "render: give either --yaw/--pitch/--roll or --reference with --reference-points");
    if (by_reference && !(reference_->count() && reference_points_->count()))
      throw ConfigError("render: --reference and --reference-points go together");
    if (by_angles) render_.angles = HeadAngles{yaw_, pitch_, roll_};
    if (!size_.empty()) render_.size = ParseCanvasSize(size_);
    render_.config = config_.Load(global);
    RunRender(render_);
    if (!global.quiet) fmt::print(stderr, "retarget: wrote {}\n", render_.output);
    return 0;
  }

 private:
  RenderRequest render_;
  double yaw_ = 0, pitch_ = 0, roll_ = 0;
  std::string size_;
  std::vector<CLI::Option*> angle_options_;
  CLI::Option* reference_ = nullptr;
  CLI::Option* reference_points_ = nullptr;
  CommandConfigArgs config_;
};

// retarget track: the tracker's points as JSON lines.
class TrackCommand : public Command {
 public:
  CLI::App* Define(CLI::App& parent) override {
    CLI::App* cmd = parent.add_subcommand(
        "track", "run only the tracker and write its points as JSON lines (for --track-file)");
    cmd->add_option("-i,--input", track_.input, "the video")->required();
    cmd->add_option("-o,--output", track_.output, "the JSON lines to write")->required();
    cmd->add_option("--rig", track_.rig_folder, "check the points against this rig's");
    cmd->add_flag("--overwrite", track_.overwrite, "replace an existing file");
    config_.Add(cmd);
    return cmd;
  }
  int Run(const GlobalArgs& global) override {
    track_.config = config_.Load(global);
    track_.quiet = global.quiet;
    PrintSummary(global, RunTrackJob(track_), track_.output);
    return 0;
  }

 private:
  TrackRequest track_;
  CommandConfigArgs config_;
};

// retarget rig check FOLDER [--preview sheet.png]
class RigCheckCommand : public Command {
 public:
  CLI::App* Define(CLI::App& rig) override {
    CLI::App* cmd =
        rig.add_subcommand("check", "validate the rig and print each photo's head angles");
    cmd->add_option("folder", folder_, "the rig folder")->required();
    cmd->add_option("--preview", preview_, "draw a contact sheet (photos, points, mesh, angles)");
    cmd->add_flag("--overwrite", overwrite_, "replace an existing contact sheet");
    return cmd;
  }
  int Run(const GlobalArgs&) override {
    RunRigCheck(folder_, preview_, overwrite_);
    return 0;
  }

 private:
  std::string folder_, preview_;
  bool overwrite_ = false;
};

// retarget rig landmarks FOLDER
class RigLandmarksCommand : public Command {
 public:
  CLI::App* Define(CLI::App& rig) override {
    CLI::App* cmd = rig.add_subcommand(
        "landmarks", "detect the 68 points of rig photos that have no .pts file, and write them");
    cmd->add_option("folder", folder_, "the rig folder")->required();
    return cmd;
  }
  int Run(const GlobalArgs&) override {
    RunRigLandmarks(folder_);
    return 0;
  }

 private:
  std::string folder_;
};

void DefineGlobalOptions(CLI::App& app, GlobalArgs& global) {
  app.set_version_flag("--version", std::string("retarget ") + RETARGET_VERSION);
  app.add_flag("-q,--quiet", global.quiet, "no progress line, no summary, errors only");
  app.add_flag("-v,--verbose", global.verbose, "more detail: -v debug, -vv everything");
  app.add_flag("--print-config", global.print_config,
               "print the effective stage configuration as YAML and exit");
  AddConfigOptions(&app, global.config_file, global.sets);
}

// Parses; help and version exit here, other parse errors are ConfigErrors. Returns the exit
// code when the command line is done with, or -1 to go on.
int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    throw ConfigError(std::string(e.what()) + " (see retarget --help)");
  }
  return -1;
}

// Logging, libav's messages, the progress line and the stop signals, as the options say.
void SetUpProcess(const GlobalArgs& global) {
  SetLogLevel(global.quiet          ? spdlog::level::err
              : global.verbose >= 2 ? spdlog::level::trace
              : global.verbose == 1 ? spdlog::level::debug
                                    : spdlog::level::info);
  BridgeLibavLog();
  status_line::Enable(!global.quiet && isatty(STDERR_FILENO));
  // Every command writes its outputs through SafeOutput: a stop signal cleans them up.
  InstallStopSignals();
}

}  // namespace

int RunCommandLine(int argc, char** argv) {
  CLI::App app{
      "retarget: re-targets a reference video's head pose and expression onto a subject,\n"
      "from a handful of the subject's photos (Mukaigawa, Nakamura, Ohta).",
      "retarget"};
  GlobalArgs global;
  DefineGlobalOptions(app, global);
  app.fallthrough();
  app.require_subcommand(0, 1);
  // The command table: each command under its parent, the main job (the top level's own
  // options) last, so that a subcommand is chosen before it.
  struct Entry {
    std::unique_ptr<Command> command;
    CLI::App* defined;
  };
  std::vector<Entry> commands;
  auto add = [&commands](CLI::App& parent, std::unique_ptr<Command> command) {
    CLI::App* defined = command->Define(parent);
    commands.push_back({std::move(command), defined});
  };
  add(app, std::make_unique<TranscodeCommand>());
  add(app, std::make_unique<RenderCommand>());
  add(app, std::make_unique<TrackCommand>());
  add(app, std::make_unique<PlanCommand>());
  add(app, std::make_unique<JoinCommand>());
  add(app, std::make_unique<BatchCommand>());
  CLI::App* rig = app.add_subcommand("rig", "check a rig folder, or detect its points");
  rig->require_subcommand(1);
  add(*rig, std::make_unique<RigCheckCommand>());
  add(*rig, std::make_unique<RigLandmarksCommand>());
  add(app, std::make_unique<RetargetCommand>());

  if (const int code = Parse(app, argc, argv); code >= 0) return code;
  SetUpProcess(global);
  if (global.print_config) {  // the defaults with --config and --set applied
    Config config = LoadConfig(global.config_file, global.sets);
    std::cout << ConfigYaml(config);
    return 0;
  }
  for (const Entry& entry : commands)
    if (entry.command->Chosen(*entry.defined)) return entry.command->Run(global);
  std::cout << app.help();
  return 2;
}

}  // namespace retarget
