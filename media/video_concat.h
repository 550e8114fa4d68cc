// Joins video-only files made one after another from one input (segments of one clip, each
// starting with a key frame and carrying the input's own timestamps) by stream copy, and
// muxes the input's audio once, from the input, so the audio never drifts at the seams.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "base/stream_info.h"
#include "media/audio_remux.h"

namespace retarget {

// What a finished video file holds, read by demuxing only.
struct VideoPart {
  std::string path;
  std::string tag;  // the container tag asked for (empty when absent)
  std::string codec;
  int width = 0, height = 0;
  Rational time_base;  // of the video stream in the file
  int64_t packets = 0;
  int64_t first_pts = 0, last_pts = 0;  // smallest and largest, in time_base
  bool starts_with_key = false;
};

// RunError naming the file when it is not a readable video.
VideoPart ProbeVideoPart(const std::string& path, const std::string& tag_key);

struct ConcatOptions {
  AudioMode audio = AudioMode::kCopy;
  int audio_bitrate_kbps = 192;
  bool faststart = true;
};

// Writes the video packets of `parts` in order, then `audio_from`'s audio, into `path`
// (the container `name_for_format`'s extension names). The parts must share codec, size
// and parameters, and their timestamps must rise from part to part (RunError otherwise).
// Returns the number of video packets written.
int64_t ConcatVideo(const std::vector<std::string>& parts, const std::string& audio_from,
                    const std::string& path, const std::string& name_for_format,
                    const ConcatOptions& options,
                    const std::function<void(const std::string&)>& warn);

}  // namespace retarget
