// The commands that run over a video: the main job and `retarget track`.
#pragma once

#include <optional>
#include <string>

#include "app/config.h"
#include "app/job.h"
#include "app/side_outputs.h"
#include "media/output_container.h"
#include "pipeline/runner.h"
#include "stages/track/landmark_detector.h"

namespace retarget {

struct RetargetRequest {
  std::string input, rig_folder, output, report, plot, debug_video;
  std::string track_file, track_dir, expression_track;
  int points_origin = 1;  // of --track-dir files
  std::optional<int64_t> neutral_frame;
  bool overwrite = false, quiet = false;
  Config config;
  // A segment (--range): only these frames are written, video only; the stages run over
  // warm_up_frames before it (further back where the face was lost then, so a held face is
  // the one the whole run holds).
  FrameRange range;
  int64_t warm_up_frames = 60;
  std::vector<FrameRange::KeyFrame> key_frames;  // where decoding may start (a plan's)
  ContainerTags tags;    // written into the output's container (a segment's identity)
  StreamOptions stream;  // the input's and output's formats, live or not
};

// decode -> track -> fit -> orient -> synthesize -> composite -> encode; returns the summary
// and the output path.
RunSummary RunRetargetJob(const RetargetRequest& request, std::string* output);

struct TrackRequest {
  std::string input, output, rig_folder;
  bool overwrite = false, quiet = false;
  Config config;
  FrameTimes* frame_times = nullptr;  // when set: every frame's pts and key frames (a plan's)
};

RunSummary RunTrackJob(const TrackRequest& request);

// `retarget track`'s pass: decodes and tracks the whole clip into `outputs` (stages that
// take the TrackResult, or only the frames), a face found after frames without one followed
// back into them. `detector` may be empty (loaded here).
RunSummary RunTrackPass(const std::string& input, const Config& config, int n_points,
                        DetectorFuture detector, std::vector<std::unique_ptr<FrameStage>> outputs,
                        const StreamOptions& stream = {});

}  // namespace retarget
