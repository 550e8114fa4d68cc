// Encodes BGR frames, frame for frame with the caller's timestamps, into a container file,
// with the input's audio carried over (AudioRemux).
//
// - libx264 (yuv420p, crf/preset/threads) or FFV1 (bgr0, lossless) for tests and
//   intermediates; the container is picked by the output name's extension.
// - Colour: converted with the input's matrix and range and tagged with them (unspecified
//   stays unspecified and is converted as BT.601 limited, as FFmpeg does).
// - Sizes: yuv420p needs even dimensions; an odd width or height loses its last column or
//   row (a note says so). The sample aspect ratio is kept.
// - Time: the encoder and stream time base are the input's; each frame's pts and duration
//   are passed through, so VFR stays VFR and 30000/1001 stays 30000/1001.
// - Finish() flushes the encoder and the audio, writes the trailer and closes the file,
//   checking each step (a full disk shows up here).
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "base/stream_info.h"
#include "media/audio_remux.h"
#include "media/av_util.h"
#include "media/output_container.h"

namespace retarget {

// kRaw: uncompressed yuv420p, for a device that takes only that (a v4l2loopback camera);
// chosen by the output, not by the configuration.
enum class VideoCodec { kH264, kFfv1, kRaw };

struct VideoWriterOptions {
  VideoCodec codec = VideoCodec::kH264;  // libx264, or ffv1 (lossless, .mkv)
  int crf = 18;                          // x264 constant rate factor, 0 = lossless
  std::string preset = "veryfast";       // x264 preset
  int threads = 0;                       // encoder threads, 0 = automatic
  AudioMode audio = AudioMode::kCopy;    // copy | aac | none
  int audio_bitrate_kbps = 192;          // when re-encoding to AAC
  bool faststart = true;                 // MP4/MOV: index at the front, plays while loading
  ContainerTags tags;                    // container metadata (a segment's identity)
  std::string format;  // FFmpeg's muxer or device (mpegts, nut, v4l2); empty: by the name
  // Live: x264 without look-ahead or B-frames (tune zerolatency), each frame out as soon as
  // it is encoded.
  bool zero_latency = false;
  // A live input's audio, handed over by its reader; null: read from the input's file.
  std::shared_ptr<LivePackets> live_audio;
};

class VideoWriter {
 public:
  using Warn = std::function<void(const std::string&)>;

  // Writes to `path`; the container is the one `name_for_format`'s extension names (pass
  // the final name when `path` is a temporary file). `input` describes the frames to come
  // and names the file whose audio is carried over.
  VideoWriter(const std::string& path, const std::string& name_for_format, const StreamInfo& input,
              VideoWriterOptions options, Warn warn);
  ~VideoWriter();

  // Encodes one frame of the input's size; pts and duration in input.time_base. Given the
  // decoded picture `bgr` came from (Frame::source), the encoder takes that picture's pixels
  // as they are and converts from `bgr` only the `changed` rectangle, when the picture is
  // in the encoder's format and colours; else the whole of `bgr`.
  void Write(const cv::Mat& bgr, int64_t pts, int64_t duration, const AVFrame* source = nullptr,
             cv::Rect changed = {});
  void Finish();
  // The part of `bgr` that Write reads, given `source` and `changed`: about `changed` where
  // it takes `source`'s pixels as they are, else all of it.
  cv::Rect Reads(const AVFrame* source, cv::Rect changed) const;

  int width() const { return width_; }
  int height() const { return height_; }
  int64_t frames() const { return frames_; }
  std::string Describe() const;  // "h264 1280x720 crf 18 veryfast, 1 audio stream: aac copied"

 private:
  // The constructor's steps: the encoder the muxer takes (checked against the
  // container and the pixel format), the encoder opened, its stream, the header written.
  const AVCodec* FindEncoder(AVPixelFormat pix_fmt);
  void OpenEncoder(const AVCodec* codec, AVPixelFormat pix_fmt);
  void AddVideoStream();
  void WriteHeader();
  void Drain(bool flushing);
  av::SwsPtr NewConverter(int width, int height) const;  // BGR to the encoder's format
  // Whether Write takes `source`'s pixels as they are (in the encoder's format and colours).
  bool Takes(const AVFrame* source) const;
  cv::Rect RectConverted(cv::Rect rect) const;
  void ConvertRect(const cv::Mat& bgr, cv::Rect rect);

  std::string path_;
  std::string name_;  // the final path, for messages
  StreamInfo input_;
  VideoWriterOptions options_;
  Warn warn_;
  std::unique_ptr<OutputContainer> container_;  // before audio_, which writes into it
  AVFormatContext* output_ = nullptr;           // container_'s
  av::CodecPtr encoder_;
  AVStream* stream_ = nullptr;
  av::SwsPtr sws_;
  av::SwsPtr rect_sws_;      // for ConvertRect, rect_size_ large
  av::FramePtr rect_frame_;  // what it converts into, then copies into place
  cv::Size rect_size_;
  av::FramePtr frame_ = av::NewFrame();
  av::PacketPtr packet_ = av::NewPacket();
  std::unique_ptr<AudioRemux> audio_;
  std::map<int64_t, int64_t> durations_;  // pts -> duration of frames in the encoder
  int width_ = 0, height_ = 0;
  int64_t frames_ = 0;
  bool header_written_ = false, finished_ = false;
};

}  // namespace retarget
