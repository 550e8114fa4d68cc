// What --input and -o name: a file, or anything else FFmpeg opens or writes (a network
// stream, standard input or output, a capture device, a v4l2loopback camera), and whether
// the input is live.
//
// A live input delivers frames as they happen: it cannot be read twice or sought, and it
// may stall. Its reads are interrupted by a stop request and by a stall longer than the
// timeout (MediaInterrupt), so that Ctrl-C or a silent sender ends the job cleanly.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <string>

#include "media/av_util.h"

namespace retarget {

struct InputSpec {
  std::string url;     // a path, a URL (udp://, tcp://, srt://, rtmp://, rtsp://), "-" or a device
  std::string format;  // FFmpeg's demuxer or device name (mpegts, v4l2); empty: guessed
  std::map<std::string, std::string> options;  // FFmpeg's (video_size, framerate, listen)
};

// "-" is standard input (FFmpeg's pipe:0); anything else as given.
std::string FfmpegUrl(const std::string& url);

// A URL with a protocol other than file:, standard input, a device format, or a path that is
// not a regular file (a FIFO, /dev/video0): what is read once, as it comes.
bool IsLiveInput(const InputSpec& spec);

// A local file, checked before opening (exists, not a folder, not empty): what IsLiveInput
// is not, "file:" URLs included.
bool IsLocalFile(const InputSpec& spec);

// "-" is standard output (FFmpeg's pipe:1); anything else as given.
std::string FfmpegOutputUrl(const std::string& url);
// An output written as a file, through a temporary one put in place at the end: not a URL
// (but file:), not "-", not a device format (v4l2).
bool IsLocalOutput(const std::string& url, const std::string& format);

// Whether FFmpeg has a muxer for `url` (by `format`, else by its name's extension): empty,
// or what is wrong, for a check before any slow work.
std::string OutputFormatProblem(const std::string& url, const std::string& format);

// A formats' and devices' registry that FFmpeg needs once for capture devices (v4l2).
void RegisterDevices();

// Interrupts FFmpeg's blocking reads: when `cancel` is set, or when nothing arrived for
// `timeout` since the last Touch() (only once Arm() was called: opening waits for a sender).
class MediaInterrupt {
 public:
  MediaInterrupt(const std::atomic<bool>* cancel, double timeout_s)
      : cancel_(cancel), timeout_s_(timeout_s) {}
  void Arm() {
    armed_ = timeout_s_ > 0;
    Touch();
  }
  void Touch() { last_ = std::chrono::steady_clock::now(); }
  bool cancelled() const { return cancel_ && cancel_->load(); }
  // Once a read was broken off for a stall, it stays so (FFmpeg may still hand out what it
  // had buffered before the next read fails).
  bool stalled() const { return stalled_; }
  double timeout_s() const { return timeout_s_; }
  AVIOInterruptCB callback() { return {&MediaInterrupt::Poll, this}; }

 private:
  static int Poll(void* self);
  bool Stalling() const;
  const std::atomic<bool>* cancel_;
  double timeout_s_;
  bool armed_ = false;
  mutable bool stalled_ = false;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

namespace av {
// Opens `spec` with its format and options and reads its stream info; `interrupt` (may be
// null) breaks its blocking reads. A local file is checked first as OpenInput(path) does.
// RunError naming the input, with the options FFmpeg did not take.
InputPtr OpenInput(const InputSpec& spec, MediaInterrupt* interrupt);
}  // namespace av

}  // namespace retarget
