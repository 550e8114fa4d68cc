// One clip cut into frame-exact segments that any job engine runs by index, and joined
// back by stream copy (docs/segments.md):
//
//   retarget plan --input ref.mp4 --rig subject/ --segments 4 -o plan.json
//   retarget --plan plan.json --segment K        (K = 0..3, anywhere, in any order)
//   retarget join plan.json -o out.mp4
//
// The plan holds what every segment must share: the input and rig (with fingerprints), the
// job's options and effective configuration, the frame count, and the whole-clip facts: the
// track of the whole clip (the first pass, made once by the plan), from which every segment
// finds the same performer's rest. Paths in a plan are relative to its folder, so a shared
// volume may be mounted anywhere.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/video_commands.h"
#include "base/json.h"
#include "stages/track/track_io.h"

namespace retarget {

struct PlanSegment {
  int index = 0;
  int64_t begin = 0, end = 0;           // frames [begin, end)
  std::string output;                   // resolved path
  int64_t first_pts = 0, last_pts = 0;  // of frames begin and end - 1, input time base
  std::string range() const;            // "0:750"
};

struct SegmentPlan {
  std::string path;  // the plan file
  std::string id;    // a hash of everything below
  std::string input, input_fingerprint;
  std::string rig, rig_fingerprint;
  Json config;                               // the effective configuration, section by section
  std::string track_file, expression_track;  // resolved paths ("" when none)
  int points_origin = 1;                     // of a track folder's .pts files
  std::optional<int64_t> neutral_frame;
  int64_t warm_up_frames = 60;
  int64_t frames = 0;
  Rational time_base;
  std::vector<FrameRange::KeyFrame> key_frames;  // where a segment's decoding may start
  std::vector<PlanSegment> segments;
};

struct PlanRequest {
  RetargetRequest job;  // input, rig, config, track file, neutral frame, expression track
  std::string plan_path;
  int segments = 0;            // this many segments, or
  double segment_seconds = 0;  // segments of about this long
  std::string segment_dir;     // where the segments go (default: beside the plan)
};

// Frames [0, frames) in `count` segments as even as whole frames allow.
std::vector<std::pair<int64_t, int64_t>> SplitFrames(int64_t frames, int count);

// How many frames before `begin` a segment warms its stages over: `warm`, or, where no face
// was tracked at begin - warm, from `warm` before the last face tracked before then (a run
// over the whole clip holds that face there). `faces` in frame order.
int64_t WarmUpFrames(const std::vector<TrackedFace>& faces, int64_t begin, int64_t warm);

// The last of `key_frames` (in frame order) at or before `frame`; frame 0 when none is.
FrameRange::KeyFrame KeyFrameAtOrBefore(const std::vector<FrameRange::KeyFrame>& key_frames,
                                        int64_t frame);

// Runs the first pass (or reads the given track's frames), splits, writes the plan file.
SegmentPlan MakePlan(const PlanRequest& request);
// ConfigError naming the file and key when it is not a plan.
SegmentPlan ReadPlan(const std::string& path);

// The segment's job as the plan says (RunError when the input or rig changed since).
RetargetRequest SegmentJob(const SegmentPlan& plan, int index);
// Whether segment `index`'s output exists, complete, from this plan (an engine's retry of
// a finished task skips it).
bool SegmentDone(const SegmentPlan& plan, int index);
// Runs segment `index` (skipped when done); returns its summary line.
std::string RunSegment(const SegmentPlan& plan, int index, bool quiet);

// Why the identity a segment's container holds (its tag's JSON text) is not segment
// `segment` of `plan`, or "" when it is.
std::string SegmentIdentityProblem(const SegmentPlan& plan, const PlanSegment& segment,
                                   const std::string& tag_text);

// Checks every segment (missing, short, from another input, rig or plan: RunError naming
// it) and joins them with the input's audio into `output`.
void JoinPlan(const SegmentPlan& plan, const std::string& output, bool overwrite);

}  // namespace retarget
