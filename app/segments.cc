#include "app/segments.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "app/job.h"
#include "app/rig_commands.h"
#include "app/side_outputs.h"
#include "base/error.h"
#include "base/fingerprint.h"
#include "base/safe_output.h"
#include "media/video_concat.h"
#include "media/video_reader.h"
#include "pipeline/logging.h"
#include "stages/decode/decode_stage.h"
#include "stages/rig/rig.h"

namespace retarget {
namespace fs = std::filesystem;

std::string SegmentIdentityProblem(const SegmentPlan& plan, const PlanSegment& segment,
                                   const std::string& tag_text) {
  const Json tag = Json::parse(tag_text, nullptr, false);
  if (!tag.is_object()) return "was not made by a plan's segment run";
  // Read by hand, not with Json::value, which throws on a key of another type.
  const auto text = [&](const char* key) {
    const auto it = tag.find(key);
    return it != tag.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  const auto index = tag.find("index");
  if (text("input") != plan.input_fingerprint) return "was made from another input";
  if (text("rig") != plan.rig_fingerprint) return "was made from another rig";
  if (text("plan") != plan.id || index == tag.end() ||
      WholeNumber(*index, INT64_MIN, INT64_MAX) != std::optional<int64_t>(segment.index))
    return "was made from another plan";
  return "";
}

namespace {

constexpr const char* kSegmentTag = "retarget_segment";

// A path as the plan keeps it: relative to the plan's folder when inside it (the folder may
// then be mounted anywhere), else absolute (the same mounts on every machine).
std::string InPlan(const fs::path& plan_dir, const std::string& path) {
  if (path.empty()) return "";
  const fs::path absolute = fs::absolute(path).lexically_normal();
  const fs::path relative = absolute.lexically_relative(fs::absolute(plan_dir).lexically_normal());
  if (relative.empty() || *relative.begin() == "..") return absolute.string();
  return relative.string();
}
// A path of the plan resolved against its folder.
std::string FromPlan(const fs::path& plan_dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (plan_dir / path).string();
}

// The folder a plan's paths are relative to.
fs::path PlanDir(const std::string& plan_path) {
  const fs::path dir = fs::path(plan_path).parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

// The configuration's YAML as JSON, scalars typed as YAML reads them.
Json YamlToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    Json object = Json::object();
    for (const auto& item : node) object[item.first.as<std::string>()] = YamlToJson(item.second);
    return object;
  }
  if (node.IsSequence()) {
    Json array = Json::array();
    for (const auto& item : node) array.push_back(YamlToJson(item));
    return array;
  }
  if (!node.IsScalar()) return nullptr;
  const std::string text = node.Scalar();
  if (node.Tag() == "!") return text;  // quoted
  if (text == "true" || text == "false") return text == "true";
  char* rest = nullptr;
  const long long integer = std::strtoll(text.c_str(), &rest, 10);
  if (!text.empty() && !*rest) return integer;
  const double real = std::strtod(text.c_str(), &rest);
  if (!text.empty() && !*rest) return real;
  return text;
}

// Segments are MP4 (H.264), whose edit list keeps a start mid-clip exact
// (output_container.h), or NUT (FFV1, which MP4 cannot hold), which keeps any time base;
// Matroska would round every time to a millisecond.
std::string DefaultSegmentName(const SegmentPlan& plan, const std::string& dir, int index) {
  const bool lossless = plan.config.value("encode", Json::object()).value("codec", "") == "ffv1";
  return (fs::path(dir) / fmt::format("{}.part{:03d}{}", fs::path(plan.path).stem().string(), index,
                                      lossless ? ".nut" : ".mp4"))
      .string();
}

Json PlanJson(const SegmentPlan& plan) {
  const fs::path dir = PlanDir(plan.path);
  Json segments = Json::array();
  for (const PlanSegment& s : plan.segments)
    segments.push_back({{"index", s.index},
                        {"range", s.range()},
                        {"output", InPlan(dir, s.output)},
                        {"first_pts", s.first_pts},
                        {"last_pts", s.last_pts}});
  Json key_frames = Json::array();
  for (const auto& key : plan.key_frames) key_frames.push_back({key.frame, key.pts});
  Json options = {{"track_file", InPlan(dir, plan.track_file)},
                  {"points_origin", plan.points_origin},
                  {"expression_track", InPlan(dir, plan.expression_track)},
                  {"neutral_frame", plan.neutral_frame ? Json(*plan.neutral_frame) : Json()},
                  {"warm_up_frames", plan.warm_up_frames},
                  {"config", plan.config}};
  return {{"version", 1},
          {"input", InPlan(dir, plan.input)},
          {"input_fingerprint", plan.input_fingerprint},
          {"rig", InPlan(dir, plan.rig)},
          {"rig_fingerprint", plan.rig_fingerprint},
          {"options", options},
          {"frames", plan.frames},
          {"time_base", fmt::format("{}/{}", plan.time_base.num, plan.time_base.den)},
          {"key_frames", key_frames},
          {"segments", segments}};
}

// What a segment's container says of where it came from.
std::string SegmentTag(const SegmentPlan& plan, const PlanSegment& segment) {
  return Json{{"plan", plan.id},
              {"index", segment.index},
              {"range", segment.range()},
              {"input", plan.input_fingerprint},
              {"rig", plan.rig_fingerprint}}
      .dump();
}

// Why a segment's file is not the plan's segment, or "" when it is.
std::string SegmentProblem(const SegmentPlan& plan, const PlanSegment& segment) {
  std::error_code ec;
  if (!fs::exists(segment.output, ec)) return "is missing";
  VideoPart part;
  try {
    part = ProbeVideoPart(segment.output, kSegmentTag);
  } catch (const RunError& e) {
    return std::string("cannot be read: ") + e.what();
  }
  if (const std::string problem = SegmentIdentityProblem(plan, segment, part.tag); !problem.empty())
    return problem;
  const int64_t frames = segment.end - segment.begin;
  if (part.packets != frames)
    return fmt::format("is short: {} of its {} frames", part.packets, frames);
  const AVRational from{plan.time_base.num, plan.time_base.den};
  const AVRational to{part.time_base.num, part.time_base.den};
  if (part.first_pts != av_rescale_q(segment.first_pts, from, to) ||
      part.last_pts != av_rescale_q(segment.last_pts, from, to))
    return "does not hold its frames' timestamps";
  if (!part.starts_with_key) return "does not start with a key frame";
  return "";
}

const PlanSegment& SegmentOf(const SegmentPlan& plan, int index) {
  if (index < 0 || index >= static_cast<int>(plan.segments.size()))
    throw ConfigError(fmt::format("--segment {}: {} has segments 0 to {}", index, plan.path,
                                  plan.segments.size() - 1));
  return plan.segments[index];
}

// The plan's input and rig are still what it was made from (RunError otherwise).
void CheckSources(const SegmentPlan& plan) {
  if (FileFingerprint(plan.input) != plan.input_fingerprint)
    throw RunError(fmt::format("{}: the input {} changed since the plan was made; make a new plan",
                               plan.path, plan.input));
  if (FolderFingerprint(plan.rig) != plan.rig_fingerprint)
    throw RunError(fmt::format("{}: the rig {} changed since the plan was made; make a new plan",
                               plan.path, plan.rig));
}

// Every frame's pts: from the first pass, which writes the whole clip's track to
// `track_out`, or (a track given: `track_out` empty) by decoding only.
FrameTimes FirstPass(const PlanRequest& request, const std::string& track_out) {
  FrameTimes times;
  const RetargetRequest& job = request.job;
  if (track_out.empty()) {
    std::vector<std::unique_ptr<FrameStage>> stages;
    stages.push_back(std::make_unique<FrameTimesStage>(&times));
    Runner runner(std::make_unique<DecodeSource>(job.input, job.config.decode), std::move(stages),
                  job.config.run);
    RunWithProgress(runner);
    return times;
  }
  TrackRequest track;
  track.input = job.input;
  track.output = track_out;
  track.rig_folder = job.rig_folder;
  track.overwrite = true;  // the plan's own file (the plan itself was checked)
  track.quiet = job.quiet;
  track.config = job.config;
  track.frame_times = &times;
  StageLogger("plan")->info("first pass: the whole clip tracked into {}", track_out);
  RunTrackJob(track);
  return times;
}

void WritePlanFile(const SegmentPlan& plan, bool overwrite) {
  SafeLineFile out(plan.path, overwrite);
  Json json = PlanJson(plan);
  json["id"] = plan.id;
  out.WriteLine(json.dump(2));
  out.Commit();
}

}  // namespace

std::string PlanSegment::range() const { return fmt::format("{}:{}", begin, end); }

std::vector<std::pair<int64_t, int64_t>> SplitFrames(int64_t frames, int count) {
  std::vector<std::pair<int64_t, int64_t>> ranges;
  count = static_cast<int>(std::clamp<int64_t>(count, 1, std::max<int64_t>(frames, 1)));
  for (int i = 0; i < count; ++i) ranges.emplace_back(frames * i / count, frames * (i + 1) / count);
  return ranges;
}

int64_t WarmUpFrames(const std::vector<TrackedFace>& faces, int64_t begin, int64_t warm) {
  int64_t start = std::max<int64_t>(0, begin - warm);
  // The last face at or before `start`.
  auto after =
      std::upper_bound(faces.begin(), faces.end(), start,
                       [](int64_t frame, const TrackedFace& f) { return frame < f.frame; });
  if (after != faces.begin() && std::prev(after)->frame != start)
    start = std::max<int64_t>(0, std::prev(after)->frame - warm);
  return begin - start;
}

FrameRange::KeyFrame KeyFrameAtOrBefore(const std::vector<FrameRange::KeyFrame>& key_frames,
                                        int64_t frame) {
  FrameRange::KeyFrame found;
  for (const auto& key : key_frames)
    if (key.frame <= frame) found = key;
  return found;
}

SegmentPlan MakePlan(const PlanRequest& request) {
  const RetargetRequest& job = request.job;
  CheckJobFiles(job.input, {request.plan_path}, job.overwrite);
  if (request.segments <= 0 && request.segment_seconds <= 0)
    throw ConfigError("plan: give --segments N or --segment-seconds S");
  SegmentPlan plan;
  plan.path = request.plan_path;
  const fs::path dir = PlanDir(plan.path);
  plan.input = job.input;
  plan.input_fingerprint = FileFingerprint(job.input);
  plan.rig = job.rig_folder;
  LoadRigWithDetector(job.rig_folder, PhotoPixels::kSizesOnly);  // a broken rig fails now
  plan.rig_fingerprint = FolderFingerprint(job.rig_folder);
  plan.config = YamlToJson(YAML::Load(ConfigYaml(job.config)));
  plan.expression_track = job.expression_track;
  plan.points_origin = job.points_origin;
  plan.neutral_frame = job.neutral_frame;
  plan.warm_up_frames = job.warm_up_frames;
  // The whole-clip facts: the track every segment reads (and finds the rest in).
  const bool track_given = !job.track_file.empty() || !job.track_dir.empty();
  plan.track_file = track_given
                        ? (job.track_file.empty() ? job.track_dir : job.track_file)
                        : (dir / (fs::path(plan.path).stem().string() + ".track.jsonl")).string();
  plan.time_base = VideoReader(job.input, {}).info().time_base;
  const FrameTimes times = FirstPass(request, track_given ? "" : plan.track_file);
  const std::vector<int64_t>& pts = times.pts;
  plan.key_frames = times.key_frames;
  plan.frames = static_cast<int64_t>(pts.size());
  if (plan.frames == 0) throw RunError(job.input + ": no frames to plan");
  int count = request.segments;
  if (count <= 0) {
    const double seconds = double(pts.back() - pts.front()) * plan.time_base.value();
    count = std::max(1, static_cast<int>(std::lround(seconds / request.segment_seconds)));
  }
  const std::string segment_dir = request.segment_dir.empty() ? dir.string() : request.segment_dir;
  for (const auto& [begin, end] : SplitFrames(plan.frames, count)) {
    PlanSegment segment;
    segment.index = static_cast<int>(plan.segments.size());
    segment.begin = begin;
    segment.end = end;
    segment.first_pts = pts[begin];
    segment.last_pts = pts[end - 1];
    segment.output = DefaultSegmentName(plan, segment_dir, segment.index);
    plan.segments.push_back(segment);
  }
  plan.id = HashText(PlanJson(plan).dump());
  WritePlanFile(plan, job.overwrite);
  return plan;
}

SegmentPlan ReadPlan(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": no such plan");
  const Json json = Json::parse(in, nullptr, false);
  const auto bad = [&](const std::string& what) {
    return ConfigError(fmt::format("{}: not a retarget plan ({})", path, what));
  };
  if (!json.is_object() || !json.contains("version") ||
      WholeNumber(json.at("version"), 1, 1) != std::optional<int64_t>(1))
    throw bad("no version 1");
  // Whole numbers read checked: a plan is a user's file, edited or damaged.
  constexpr int64_t kMaxFrame = int64_t{1} << 40;
  const auto whole = [&](const Json& value, const std::string& key, int64_t lo, int64_t hi) {
    const auto v = WholeNumber(value, lo, hi);
    if (!v) throw bad(fmt::format("{}: expected a whole number in [{}, {}]", key, lo, hi));
    return *v;
  };
  const fs::path dir = PlanDir(path);
  SegmentPlan plan;
  plan.path = path;
  try {
    plan.id = json.at("id").get<std::string>();
    plan.input = FromPlan(dir, json.at("input").get<std::string>());
    plan.input_fingerprint = json.at("input_fingerprint").get<std::string>();
    plan.rig = FromPlan(dir, json.at("rig").get<std::string>());
    plan.rig_fingerprint = json.at("rig_fingerprint").get<std::string>();
    const Json& options = json.at("options");
    plan.track_file = FromPlan(dir, options.at("track_file").get<std::string>());
    plan.points_origin =
        static_cast<int>(whole(options.at("points_origin"), "points_origin", 0, 1));
    plan.expression_track = FromPlan(dir, options.at("expression_track").get<std::string>());
    if (!options.at("neutral_frame").is_null())
      plan.neutral_frame = whole(options.at("neutral_frame"), "neutral_frame", 0, kMaxFrame);
    plan.warm_up_frames = whole(options.at("warm_up_frames"), "warm_up_frames", 0, kMaxFrame);
    plan.config = options.at("config");
    plan.frames = whole(json.at("frames"), "frames", 0, kMaxFrame);
    const std::string tb = json.at("time_base").get<std::string>();
    if (std::sscanf(tb.c_str(), "%d/%d", &plan.time_base.num, &plan.time_base.den) != 2)
      throw bad("time_base");
    for (const Json& key : json.at("key_frames"))
      plan.key_frames.push_back({whole(key.at(0), "key_frames", 0, kMaxFrame),
                                 whole(key.at(1), "key_frames", INT64_MIN, INT64_MAX)});
    for (const Json& s : json.at("segments")) {
      PlanSegment segment;
      segment.index = static_cast<int>(whole(s.at("index"), "segments' index", 0, INT32_MAX));
      const FrameRange range = ParseFrameRange(s.at("range").get<std::string>(), "range");
      segment.begin = static_cast<int64_t>(range.begin);
      segment.end = static_cast<int64_t>(range.end);
      segment.output = FromPlan(dir, s.at("output").get<std::string>());
      segment.first_pts = whole(s.at("first_pts"), "first_pts", INT64_MIN, INT64_MAX);
      segment.last_pts = whole(s.at("last_pts"), "last_pts", INT64_MIN, INT64_MAX);
      plan.segments.push_back(segment);
    }
  } catch (const Json::exception& e) {
    throw bad(e.what());
  }
  if (HashText(PlanJson(plan).dump()) != plan.id) throw bad("edited since it was made");
  return plan;
}

RetargetRequest SegmentJob(const SegmentPlan& plan, int index) {
  const PlanSegment& segment = SegmentOf(plan, index);
  CheckSources(plan);
  RetargetRequest job;
  job.input = plan.input;
  job.rig_folder = plan.rig;
  job.output = segment.output;
  job.overwrite = true;  // the plan's own file: an unfinished or stale one is redone
  job.config = LoadConfigText(plan.config.dump(), plan.path + ": options.config");
  job.track_file = plan.track_file;
  if (fs::is_directory(plan.track_file)) job.track_dir = plan.track_file, job.track_file.clear();
  job.expression_track = plan.expression_track;
  job.points_origin = plan.points_origin;
  job.neutral_frame = plan.neutral_frame;
  job.range.begin = static_cast<double>(segment.begin);
  job.range.end = static_cast<double>(segment.end);
  job.warm_up_frames = plan.warm_up_frames;
  job.key_frames = plan.key_frames;
  job.tags = {{kSegmentTag, SegmentTag(plan, segment)}};
  return job;
}

bool SegmentDone(const SegmentPlan& plan, int index) {
  return SegmentProblem(plan, SegmentOf(plan, index)).empty();
}

std::string RunSegment(const SegmentPlan& plan, int index, bool quiet) {
  RetargetRequest job = SegmentJob(plan, index);
  if (SegmentDone(plan, index))
    return fmt::format("segment {} ({}) is done already -> {}", index, plan.segments[index].range(),
                       job.output);
  job.quiet = quiet;
  std::string output;
  return SummaryLine(RunRetargetJob(job, &output), output);
}

void JoinPlan(const SegmentPlan& plan, const std::string& output, bool overwrite) {
  CheckJobFiles(plan.input, {output}, overwrite);
  if (FileFingerprint(plan.input) != plan.input_fingerprint)
    throw RunError(
        fmt::format("{}: the input {} changed since the plan was made", plan.path, plan.input));
  std::vector<std::string> parts;
  for (const PlanSegment& segment : plan.segments) {
    const std::string problem = SegmentProblem(plan, segment);
    if (!problem.empty())
      throw RunError(
          fmt::format("cannot join: segment {} ({}) {}; run retarget --plan {} "
                      "--segment {}",
                      segment.index, segment.output, problem, plan.path, segment.index));
    parts.push_back(segment.output);
  }
  const Config config = LoadConfigText(plan.config.dump(), plan.path + ": options.config");
  ConcatOptions options;
  options.audio = config.encode.audio;
  options.audio_bitrate_kbps = config.encode.audio_bitrate_kbps;
  options.faststart = config.encode.faststart;
  auto log = StageLogger("join");
  SafeOutput out(output, overwrite);
  const int64_t frames = ConcatVideo(parts, plan.input, out.temp_path(), output, options,
                                     [&](const std::string& w) { log->warn("{}", w); });
  if (frames != plan.frames)
    throw RunError(fmt::format("joined {} frames, the plan has {}", frames, plan.frames));
  out.Commit();
}

}  // namespace retarget
