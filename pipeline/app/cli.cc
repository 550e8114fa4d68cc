#include "pipeline/app/cli.h"

#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "pipeline/app/config.h"
#include "pipeline/app/job.h"
#include "pipeline/app/libav_log.h"
#include "pipeline/app/rig_commands.h"
#include "pipeline/app/video_commands.h"
#include "pipeline/error.h"
#include "pipeline/logging.h"
#include "pipeline/safe_output.h"
#include "pipeline/version.h"

namespace retarget {
namespace {

// Options every command that runs the pipeline takes.
struct PipelineArgs {
  std::string input, output, config_file;
  std::vector<std::string> sets;
  bool overwrite = false;
};

// --config FILE and repeatable --set section.key=value.
void AddConfigOptions(CLI::App* cmd, std::string& file, std::vector<std::string>& sets) {
  cmd->add_option("--config", file, "stage configuration YAML");
  cmd->add_option("--set", sets, "override one configuration key: section.key=value")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void AddPipelineOptions(CLI::App* cmd, PipelineArgs& args) {
  cmd->add_option("-i,--input", args.input, "the reference video")->required();
  cmd->add_option("-o,--output", args.output, "the output video (.mp4, .mkv, .mov)");
  AddConfigOptions(cmd, args.config_file, args.sets);
  cmd->add_flag("--overwrite", args.overwrite, "replace an existing output file");
}

// A command's configuration: the top-level --config unless the command names its own, then
// the top-level --set overrides followed by the command's.
Config CommandConfig(const std::string& top_file, const std::vector<std::string>& top_sets,
                     const std::string& file, const std::vector<std::string>& sets) {
  std::vector<std::string> all = top_sets;
  all.insert(all.end(), sets.begin(), sets.end());
  return LoadConfig(file.empty() ? top_file : file, all);
}

}  // namespace

int RunCommandLine(int argc, char** argv) {
  CLI::App app{
      "retarget: re-targets a reference video's head pose and expression onto a subject,\n"
      "from a handful of the subject's photos (Mukaigawa, Nakamura, Ohta).",
      "retarget"};
  app.set_version_flag("--version", std::string("retarget ") + RETARGET_VERSION);
  bool quiet = false;
  int verbose = 0;
  app.add_flag("-q,--quiet", quiet, "no progress line, no summary, errors only");
  app.add_flag("-v,--verbose", verbose, "more detail: -v debug, -vv everything");
  bool print_config = false;
  app.add_flag("--print-config", print_config,
               "print the effective stage configuration as YAML and exit");
  std::string config_file;
  std::vector<std::string> top_sets;
  AddConfigOptions(&app, config_file, top_sets);
  // The main job: retarget --input ref.mp4 --rig subject/
  RetargetRequest main_job;
  int64_t neutral_frame = -1;
  app.add_option("-i,--input", main_job.input, "the reference video (the performer)");
  app.add_option("--rig", main_job.rig_folder, "the subject's rig folder");
  app.add_option("-o,--output", main_job.output,
                 "the output video (default <input>.retargeted.mp4)");
  app.add_option("--report", main_job.report, "write a JSON line per frame (docs/report.md)");
  app.add_option("--debug-video", main_job.debug_video,
                 "also write a 2x2 video: tracked points, synthesized face and mesh, blending "
                 "sources, composite");
  app.add_option("--plot", main_job.plot,
                 "draw yaw/pitch/roll and expression weights over time (.png)");
  CLI::Option* track_file_opt =
      app.add_option("--track-file", main_job.track_file,
                     "points instead of the built-in tracker: JSON lines or an OpenFace CSV");
  app.add_option("--track-dir", main_job.track_dir,
                 "points from a folder of per-frame .pts (300-VW)")
      ->excludes(track_file_opt);
  app.add_option("--points-origin", main_job.points_origin,
                 "first pixel centre of --track-dir .pts files: 1 (300-VW, default) or 0")
      ->check(CLI::Range(0, 1));
  app.add_option("--expression-track", main_job.expression_track,
                 "impose expression weights from keyframes (YAML)");
  app.add_option(
      "--neutral-frame", neutral_frame,
      "the performer's neutral frame for fit.mode relative (default: the first with a face)");
  app.add_flag("--overwrite", main_job.overwrite, "replace existing output files");
  app.fallthrough();
  app.require_subcommand(0, 1);

  // Copies a video through decode and encode only: the frame-exact video path without the
  // face stages (tests, benchmarks, checking an input). Not listed in --help.
  PipelineArgs transcode_args;
  CLI::App* transcode = app.add_subcommand("transcode", "decode and encode only")->group("");
  AddPipelineOptions(transcode, transcode_args);

  // retarget render: the subject as a still, at angles or at a reference photo's pose.
  RenderRequest render;
  std::string render_config, render_size;
  std::vector<std::string> render_sets;
  double yaw = 0, pitch = 0, roll = 0;
  CLI::App* render_cmd = app.add_subcommand(
      "render", "render the subject as a still: at angles, or onto a reference photo");
  render_cmd->add_option("--rig", render.rig_folder, "the subject's rig folder")->required();
  CLI::Option* yaw_opt =
      render_cmd->add_option("--yaw", yaw, "degrees, positive: nose to image right");
  CLI::Option* pitch_opt = render_cmd->add_option("--pitch", pitch, "degrees, positive: chin up");
  CLI::Option* roll_opt = render_cmd->add_option("--roll", roll, "degrees, positive: clockwise");
  CLI::Option* ref_opt = render_cmd->add_option("--reference", render.reference,
                                                "a photo to render onto, at its pose");
  CLI::Option* ref_pts_opt = render_cmd->add_option(
      "--reference-points", render.reference_points,
      "the reference photo's points (.pts, the rig's markup, -1 -1 where unknown; 4 or more)");
  render_cmd
      ->add_option("--points-origin", render.points_origin,
                   "coordinate of the first pixel's centre in .pts files read and written "
                   "here: 0 or 1 (default: the rig's points_origin)")
      ->check(CLI::Range(0, 1));
  render_cmd->add_option("--expression", render.expression,
                         "expression weights, e.g. smile=0.7,neutral=0.3 (default: the first)");
  render_cmd->add_option("--size", render_size,
                         "canvas WxH for angles (default: the rig's photos)");
  render_cmd->add_option("-o,--output", render.output, "the image to write (.png keeps alpha)")
      ->required();
  render_cmd->add_option("--points-out", render.points_out, "also write the face's points (.pts)");
  render_cmd->add_flag("--overwrite", render.overwrite, "replace existing files");
  AddConfigOptions(render_cmd, render_config, render_sets);

  // retarget track
  TrackRequest track_job;
  std::string track_config;
  std::vector<std::string> track_sets;
  CLI::App* track_cmd = app.add_subcommand(
      "track", "run only the tracker and write its points as JSON lines (for --track-file)");
  track_cmd->add_option("-i,--input", track_job.input, "the video")->required();
  track_cmd->add_option("-o,--output", track_job.output, "the JSON lines to write")->required();
  track_cmd->add_option("--rig", track_job.rig_folder, "check the points against this rig's");
  track_cmd->add_flag("--overwrite", track_job.overwrite, "replace an existing file");
  AddConfigOptions(track_cmd, track_config, track_sets);

  // retarget rig check | landmarks
  CLI::App* rig_cmd = app.add_subcommand("rig", "check a rig folder, or detect its points");
  rig_cmd->require_subcommand(1);
  std::string rig_folder, preview;
  bool preview_overwrite = false;
  CLI::App* check_cmd =
      rig_cmd->add_subcommand("check", "validate the rig and print each photo's head angles");
  check_cmd->add_option("folder", rig_folder, "the rig folder")->required();
  check_cmd->add_option("--preview", preview,
                        "draw a contact sheet (photos, points, mesh, angles)");
  check_cmd->add_flag("--overwrite", preview_overwrite, "replace an existing contact sheet");
  CLI::App* landmarks_cmd = rig_cmd->add_subcommand(
      "landmarks", "detect the 68 points of rig photos that have no .pts file, and write them");
  landmarks_cmd->add_option("folder", rig_folder, "the rig folder")->required();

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

  SetLogLevel(quiet          ? spdlog::level::err
              : verbose >= 2 ? spdlog::level::trace
              : verbose == 1 ? spdlog::level::debug
                             : spdlog::level::info);
  BridgeLibavLog();
  status_line::Enable(!quiet && isatty(STDERR_FILENO));
  // Every command writes its outputs through SafeOutput: a stop signal cleans them up.
  InstallStopSignals();

  if (print_config) {  // the defaults with --config and --set applied
    Config config = LoadConfig(config_file, top_sets);
    std::cout << ConfigLoader(config.Sections()).Dump();
    return 0;
  }
  if (render_cmd->parsed()) {
    const bool by_angles = yaw_opt->count() || pitch_opt->count() || roll_opt->count();
    const bool by_reference = ref_opt->count() || ref_pts_opt->count();
    if (by_angles == by_reference)
      throw ConfigError(
          "render: give either --yaw/--pitch/--roll or --reference with "
          "--reference-points");
    if (by_reference && !(ref_opt->count() && ref_pts_opt->count()))
      throw ConfigError("render: --reference and --reference-points go together");
    if (by_angles) render.angles = HeadAngles{yaw, pitch, roll};
    if (!render_size.empty()) {
      int w = 0, h = 0;
      char x = 0, extra = 0;
      if (std::sscanf(render_size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' ||
          w < 16 || h < 16 || w > 16384 || h > 16384)
        throw ConfigError("--size " + render_size + ": expected WxH from 16x16 to 16384x16384");
      render.size = {w, h};
    }
    render.config = CommandConfig(config_file, top_sets, render_config, render_sets);
    RunRender(render);
    if (!quiet) fmt::print(stderr, "retarget: wrote {}\n", render.output);
    return 0;
  }
  if (track_cmd->parsed()) {
    track_job.config = CommandConfig(config_file, top_sets, track_config, track_sets);
    track_job.quiet = quiet;
    const RunSummary summary = RunTrackJob(track_job);
    if (!quiet) fmt::print(stderr, "retarget: {}\n", SummaryLine(summary, track_job.output));
    return 0;
  }
  if (check_cmd->parsed()) {
    RunRigCheck(rig_folder, preview, preview_overwrite);
    return 0;
  }
  if (landmarks_cmd->parsed()) {
    RunRigLandmarks(rig_folder);
    return 0;
  }
  if (transcode->parsed()) {
    JobRequest job;
    job.config =
        CommandConfig(config_file, top_sets, transcode_args.config_file, transcode_args.sets);
    StageLogger("config")->debug("effective configuration:\n{}",
                                 ConfigLoader(job.config.Sections()).Dump());
    job.input = transcode_args.input;
    job.output =
        transcode_args.output.empty() ? DefaultOutputPath(job.input) : transcode_args.output;
    job.overwrite = transcode_args.overwrite;
    job.quiet = quiet;
    const std::string output = job.output;
    const RunSummary summary = RunJob(std::move(job));
    if (!quiet) fmt::print(stderr, "retarget: {}\n", SummaryLine(summary, output));
    return 0;
  }
  if (!main_job.input.empty() || !main_job.rig_folder.empty()) {
    if (main_job.input.empty()) throw ConfigError("--input is required (the reference video)");
    if (main_job.rig_folder.empty())
      throw ConfigError("--rig is required (the subject's rig folder)");
    main_job.config = LoadConfig(config_file, top_sets);
    StageLogger("config")->debug("effective configuration:\n{}",
                                 ConfigLoader(main_job.config.Sections()).Dump());
    if (neutral_frame >= 0) main_job.neutral_frame = neutral_frame;
    main_job.quiet = quiet;
    std::string output;
    const RunSummary summary = RunRetargetJob(main_job, &output);
    if (!quiet) fmt::print(stderr, "retarget: {}\n", SummaryLine(summary, output));
    return 0;
  }
  std::cout << app.help();
  return 2;
}

}  // namespace retarget
