#include "tests/testing/helpers.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>
#include <csignal>

#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

extern char** environ;

namespace retarget::testing {
namespace {

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

}  // namespace

TempDir::TempDir() {
  static int counter = 0;
  std::random_device rd;
  path_ =
      fs::temp_directory_path() / ("retarget-test-" + std::to_string(::getpid()) + "-" +
                                   std::to_string(counter++) + "-" + std::to_string(rd() % 100000));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(path_, ec);
}

std::vector<std::string> TempDir::List() const {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

CommandResult RunCommand(const std::vector<std::string>& argv) {
  TempDir capture;
  const std::string out_path = capture / "out", err_path = capture / "err";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  CommandResult result;
  if (posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ) == 0) {
    int status = 0;
    waitpid(pid, &status, 0);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  posix_spawn_file_actions_destroy(&actions);
  result.out = ReadAll(out_path);
  result.err = ReadAll(err_path);
  return result;
}

CommandResult RunRetarget(const std::vector<std::string>& args) {
  std::vector<std::string> argv{RetargetBinary()};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunCommand(argv);
}

int SpawnWhenWriting(std::vector<std::string> argv, const TempDir& dir, int temps) {
  return SpawnWhenWriting(std::move(argv), dir.path(), temps);
}

int SpawnWhenWriting(std::vector<std::string> argv, const fs::path& dir, int temps) {
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, argv[0].c_str(), nullptr, nullptr, args.data(), environ) == 0);
  // Event-driven: a job opens its outputs after the first pass, which under the sanitizers
  // on a loaded machine takes a minute; the wait is long only when something is wrong.
  for (int i = 0; i < 4800; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    int n = 0;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      n += entry.path().filename().string().find("retarget-tmp") != std::string::npos;
    if (n >= temps) return pid;
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  FAIL("no temporary output appeared within 2 minutes");
  return pid;
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

void Ffmpeg(const std::vector<std::string>& args) {
  std::vector<std::string> argv{"ffmpeg", "-nostdin", "-y", "-v", "error"};
  argv.insert(argv.end(), args.begin(), args.end());
  const CommandResult r = RunCommand(argv);
  INFO("ffmpeg failed: " << r.err);
  REQUIRE(r.exit_code == 0);
}

VideoProbe Probe(const std::string& path) {
  VideoProbe p;
  const auto stream =
      RunCommand({"ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                  "stream=width,height,codec_name,pix_fmt,r_frame_rate,avg_frame_"
                  "rate,color_range,color_space,start_time:stream_side_data="
                  "rotation",
                  "-of", "default=noprint_wrappers=1", path});
  for (const auto& line : Lines(stream.out)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    if (k == "width") p.width = std::stoi(v);
    if (k == "height") p.height = std::stoi(v);
    if (k == "codec_name") p.codec = v;
    if (k == "pix_fmt") p.pix_fmt = v;
    if (k == "r_frame_rate") p.r_frame_rate = v;
    if (k == "avg_frame_rate") p.avg_frame_rate = v;
    if (k == "color_range") p.color_range = v;
    if (k == "color_space") p.color_space = v;
    if (k == "rotation") p.rotation = v;
    if (k == "start_time" && v != "N/A") p.video_start = std::stod(v);
  }
  const auto frames =
      RunCommand({"ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                  "frame=best_effort_timestamp_time", "-of", "csv=p=0", path});
  for (const auto& line : Lines(frames.out))
    if (line != "N/A") p.frame_times.push_back(std::stod(line));
  // Matroska keeps stream durations in a DURATION tag ("00:00:02.000000000").
  const auto audio = RunCommand({"ffprobe", "-v", "error", "-select_streams", "a", "-show_entries",
                                 "stream=codec_name,start_time,duration:stream_tags=DURATION",
                                 "-of", "csv=p=0", path});
  for (const auto& line : Lines(audio.out)) {
    std::stringstream fields(line);
    std::string codec, start, duration, tag;
    std::getline(fields, codec, ',');
    std::getline(fields, start, ',');
    std::getline(fields, duration, ',');
    std::getline(fields, tag, ',');
    if ((duration == "N/A" || duration.empty()) && tag.size() >= 8) {
      const double h = std::stod(tag.substr(0, 2)), m = std::stod(tag.substr(3, 2));
      duration = std::to_string(h * 3600 + m * 60 + std::stod(tag.substr(6)));
    }
    ++p.audio_streams;
    p.audio_codecs.push_back(codec);
    p.audio_starts.push_back(start == "N/A" || start.empty() ? 0.0 : std::stod(start));
    p.audio_durations.push_back(duration == "N/A" || duration.empty() ? 0.0 : std::stod(duration));
  }
  return p;
}

std::vector<cv::Mat> DecodeWithFfmpeg(const std::string& path, int max_frames) {
  const VideoProbe probe = Probe(path);
  TempDir dir;
  const std::string raw = dir / "frames.bgr";
  // passthrough: every decoded frame once, never duplicated to a constant rate.
  const std::vector<std::string> args{
      "-i",        path,          "-frames:v", std::to_string(max_frames),
      "-fps_mode", "passthrough", "-f",        "rawvideo",
      "-pix_fmt",  "bgr24",       raw};
  Ffmpeg(args);
  const std::string bytes = ReadAll(raw);
  // ffmpeg rotates: the frame size is the upright one.
  int w = probe.width, h = probe.height;
  if (probe.rotation == "90" || probe.rotation == "-90" || probe.rotation == "270" ||
      probe.rotation == "-270")
    std::swap(w, h);
  std::vector<cv::Mat> frames;
  const size_t size = size_t(w) * h * 3;
  for (size_t off = 0; size && off + size <= bytes.size(); off += size) {
    cv::Mat m(h, w, CV_8UC3);
    std::memcpy(m.data, bytes.data() + off, size);
    frames.push_back(m);
  }
  return frames;
}

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.type() == b.type());
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2] + m[3]) / a.channels();
}

void DamageFile(const std::string& path, double from, double to, int every, int count) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  const auto size = static_cast<double>(fs::file_size(path));
  std::mt19937 rng(7);
  for (auto pos = static_cast<std::streamoff>(size * from); static_cast<double>(pos) < size * to;
       pos += every) {
    f.seekp(pos);
    for (int i = 0; i < count; ++i) f.put(static_cast<char>(rng() & 0xff));
  }
}

void TruncateFile(const std::string& path, double fraction) {
  fs::resize_file(path,
                  static_cast<uintmax_t>(static_cast<double>(fs::file_size(path)) * fraction));
}

}  // namespace retarget::testing

#include <opencv2/imgcodecs.hpp>

#include "tests/testing/moving_face.h"

namespace retarget::testing {

void WriteClip(const std::string& path, int frames, double fps,
               const std::function<cv::Mat(int t)>& frame, bool audio) {
  TempDir dir;
  for (int t = 0; t < frames; ++t) {
    char name[64];
    std::snprintf(name, sizeof(name), "f%05d.png", t);
    cv::imwrite(dir / name, frame(t));
  }
  std::vector<std::string> args{"-framerate", std::to_string(int(fps)), "-i", dir / "f%05d.png"};
  if (audio) args.insert(args.end(), {"-f", "lavfi", "-i", "sine=frequency=330:sample_rate=48000"});
  args.insert(args.end(),
              {"-frames:v", std::to_string(frames), "-c:v", "libx264", "-pix_fmt", "yuv420p"});
  if (audio) args.insert(args.end(), {"-c:a", "aac", "-shortest"});
  args.push_back(path);
  Ffmpeg(args);
}

void WriteMovingFaceClip(const std::string& path, const MovingFaceOptions& options, int frames,
                         bool audio, int gap_from, int gap_to,
                         const std::function<void(int t, cv::Mat& frame)>& edit) {
  const MovingFace clip(options);
  cv::Mat empty(options.size, CV_8UC3);
  cv::randu(empty, 60, 120);
  WriteClip(
      path, frames, options.fps,
      [&](int t) {
        const bool gap = t >= gap_from && t < gap_to;
        cv::Mat frame = gap ? empty.clone() : clip.Frame(t, nullptr);
        if (edit) edit(t, frame);
        return frame;
      },
      audio);
}

}  // namespace retarget::testing
