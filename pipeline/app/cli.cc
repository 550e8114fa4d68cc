#include "pipeline/app/cli.h"

#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "pipeline/app/config.h"
#include "pipeline/app/job.h"
#include "pipeline/app/libav_log.h"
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

void AddPipelineOptions(CLI::App* cmd, PipelineArgs& args) {
  cmd->add_option("-i,--input", args.input, "the reference video")->required();
  cmd->add_option("-o,--output", args.output, "the output video (.mp4, .mkv, .mov)");
  cmd->add_option("--config", args.config_file, "stage configuration YAML");
  cmd->add_option("--set", args.sets, "override one configuration key: section.key=value")
      ->take_last()
      ->allow_extra_args(false)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_flag("--overwrite", args.overwrite, "replace an existing output file");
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
  app.add_option("--config", config_file, "stage configuration YAML");
  app.add_option("--set", top_sets, "override one configuration key: section.key=value")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.fallthrough();
  app.require_subcommand(0, 1);

  // Copies a video through decode and encode only: the frame-exact video path without the
  // face stages (tests, benchmarks, checking an input). Not listed in --help.
  PipelineArgs transcode_args;
  CLI::App* transcode = app.add_subcommand("transcode", "decode and encode only")->group("");
  AddPipelineOptions(transcode, transcode_args);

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

  if (print_config) {  // the defaults with --config and --set applied
    Config config = LoadConfig(config_file, top_sets);
    std::cout << ConfigLoader(config.Sections()).Dump();
    return 0;
  }
  if (transcode->parsed()) {
    std::vector<std::string> sets = top_sets;
    sets.insert(sets.end(), transcode_args.sets.begin(), transcode_args.sets.end());
    const std::string file =
        transcode_args.config_file.empty() ? config_file : transcode_args.config_file;
    JobRequest job;
    job.config = LoadConfig(file, sets);
    StageLogger("config")->debug("effective configuration:\n{}",
                                 ConfigLoader(job.config.Sections()).Dump());
    job.input = transcode_args.input;
    job.output =
        transcode_args.output.empty() ? DefaultOutputPath(job.input) : transcode_args.output;
    job.overwrite = transcode_args.overwrite;
    job.quiet = quiet;
    InstallStopSignals();
    const std::string output = job.output;
    const RunSummary summary = RunJob(std::move(job));
    if (!quiet) fmt::print(stderr, "retarget: {}\n", SummaryLine(summary, output));
    return 0;
  }
  std::cout << app.help();
  return 2;
}

}  // namespace retarget
