// The commands that run over a video: the main job and `retarget track`.
#pragma once

#include <optional>
#include <string>

#include "app/config.h"
#include "framework/runner.h"

namespace retarget {

struct RetargetRequest {
  std::string input, rig_folder, output, report, plot, debug_video;
  std::string track_file, track_dir, expression_track;
  int points_origin = 1;  // of --track-dir files
  std::optional<int64_t> neutral_frame;
  bool overwrite = false, quiet = false;
  Config config;
};

// decode -> track -> fit -> orient -> synthesize -> composite -> encode; returns the summary
// and the output path.
RunSummary RunRetargetJob(const RetargetRequest& request, std::string* output);

struct TrackRequest {
  std::string input, output, rig_folder;
  bool overwrite = false, quiet = false;
  Config config;
};

RunSummary RunTrackJob(const TrackRequest& request);

}  // namespace retarget
