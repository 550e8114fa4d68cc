// Test helpers: temporary folders, running the real retarget binary and ffmpeg/ffprobe,
// fixture clips made at test time, and reading what a video file holds.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace retarget::testing {

namespace fs = std::filesystem;

// A fresh folder under the system temp dir, removed with its contents on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  // Names of the entries in the folder, sorted.
  std::vector<std::string> List() const;

 private:
  fs::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs argv[0] with the arguments (no shell), capturing stdout and stderr.
CommandResult RunCommand(const std::vector<std::string>& argv);
// The retarget binary built with these tests, with `args`.
CommandResult RunRetarget(const std::vector<std::string>& args);
std::string RetargetBinary();
std::string SourceDir();  // the repository
std::string SharedDir();  // ../shared beside the repository

// Starts argv[0] with the arguments (no shell, stdout and stderr inherited) and returns its
// pid once `dir` holds `temps` temporary outputs (".*retarget-tmp*": frames are flowing);
// fails the test if none appear within 10 s.
int SpawnWhenWriting(std::vector<std::string> argv, const TempDir& dir, int temps = 1);
int SpawnWhenWriting(std::vector<std::string> argv, const fs::path& dir, int temps = 1);

// The lines of a text file.
std::vector<std::string> ReadLines(const std::string& path);

// Runs ffmpeg -y -v error <args>; fails the test (REQUIRE) if ffmpeg fails.
void Ffmpeg(const std::vector<std::string>& args);

// Writes `frames` frames, frame t (BGR) being frame(t), as an H.264 MP4 at `fps` (with a tone
// as audio when `audio`).
void WriteClip(const std::string& path, int frames, double fps,
               const std::function<cv::Mat(int t)>& frame, bool audio = false);

// What ffprobe says about a file.
struct VideoProbe {
  int width = 0, height = 0;
  std::string codec, pix_fmt, r_frame_rate, avg_frame_rate, color_range, color_space;
  std::string rotation;             // "" when the stream has no display matrix
  std::vector<double> frame_times;  // pts of every video frame, seconds, presentation order
  int audio_streams = 0;
  std::vector<std::string> audio_codecs;
  std::vector<double> audio_durations;  // seconds, per audio stream
  std::vector<double> audio_starts;     // start_time, per audio stream
  double video_start = 0;
};
VideoProbe Probe(const std::string& path);

// Every frame of the first video stream as ffmpeg decodes it (autorotated), 8-bit BGR.
std::vector<cv::Mat> DecodeWithFfmpeg(const std::string& path, int max_frames = 1 << 30);

// Mean absolute difference of two images of the same size and type.
double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b);

// Overwrites `count` bytes every `every` bytes between the fractions [from, to) of the file.
void DamageFile(const std::string& path, double from, double to, int every, int count);
// Keeps the first `fraction` of the file.
void TruncateFile(const std::string& path, double fraction);

}  // namespace retarget::testing
