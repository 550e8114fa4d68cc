// Decodes the video stream of any file FFmpeg reads into upright 8-bit BGR frames.
//
// - Orientation: the display matrix is applied to the pixels as `ffmpeg -autorotate` does
//   (multiples of 90 degrees), and the delivered size and sample aspect are the upright
//   ones.
// - Colour: swscale is told the source's range and matrix explicitly (unspecified = BT.601
//   limited, as FFmpeg assumes).
// - Time: best_effort_timestamp; a frame without one gets the previous pts plus one frame
//   at the stream's rate; pts strictly increase (a repeated pts is moved one tick on).
// - Damage: decoding goes on through bit errors. Frames the decoder flags are counted as
//   corrupt; a packet that yields no frame after a decode error is replaced by a repeat of
//   the previous frame with the lost packet's pts, so the frame count is kept. `strict`
//   makes the first error fatal; past `max_error_rate` the run fails at the end.
// - End: the decoder is flushed; an input that ends inside a packet or fragment is noted
//   (ended_early) and everything decodable is delivered.
#pragma once

#include <opencv2/core.hpp>

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include "base/stream_info.h"
#include "media/av_util.h"
#include "media/live_packets.h"
#include "media/media_url.h"
#include "media/picture_colour.h"

namespace retarget {

struct VideoReaderOptions {
  int threads = 0;                // decoder threads, 0 = one per four cores
  double max_megapixels = 40.0;   // larger frames are refused
  bool strict = false;            // the first decode error ends the run
  double max_error_rate = 0.667;  // share of damaged frames above which the run fails
  bool keep_source = false;       // also give out the decoded picture (DecodedFrame::source)
  // A quick look (points, not pictures to keep): the decoder skips its deblocking filter.
  bool skim = false;
  // With keep_source: the picture's colours left to convert on demand (DecodedFrame::source,
  // PictureColour) where the source is the picture as it is: `bgr` is allocated, not filled.
  bool colour_on_demand = false;
  // Frames (by index and pts) whose picture is wanted; the others come without one (empty
  // bgr). Empty: every frame's.
  std::function<bool(int64_t frame, int64_t pts)> picture_wanted;
  // What the input is beyond its name (media_input.h): FFmpeg's format and options.
  std::string format;
  std::map<std::string, std::string> format_options;
  // A live input's reads: broken off, as the stream's end, by a stop request, or when
  // nothing arrives for stall_timeout_s (0: never; DecodeStats::stalled).
  const std::atomic<bool>* cancel = nullptr;
  double stall_timeout_s = 0;
  // A live input's audio: its packets handed to a writer as they are read (set: the audio
  // streams are read, not discarded).
  std::shared_ptr<LivePackets> live_audio;
};

struct DecodedFrame {
  cv::Mat bgr;                  // 8-bit BGR
  bool colour_pending = false;  // `bgr` not filled: its colours are to come from `source`
  // The decoded picture when `bgr` is it converted as it is (not turned or resized).
  std::shared_ptr<const AVFrame> source;
  int64_t pts = 0;
  int64_t duration = 0;
  bool corrupt = false;  // flagged by the decoder, or a repeat standing in for a lost frame
  bool key = false;      // a key frame: decoding may start here
};

struct DecodeStats {
  int64_t frames = 0;
  int64_t corrupt = 0;        // includes the repeats
  int64_t repeated = 0;       // lost frames replaced by the previous picture
  int64_t decode_errors = 0;  // packets or frames the decoder rejected
  int64_t pts_fixed = 0;      // timestamps synthesized or moved to keep them increasing
  int64_t resized = 0;        // frames of another size fitted to the first frame's size
  bool ended_early = false;
  bool stopped = false;       // a stop request ended a live input
  bool stalled = false;       // a live input delivered nothing for stall_timeout_s: ended there
  std::string end_note;       // why the input is considered to have ended early
  std::string rotation_note;  // set when the display matrix could not be applied
};

class VideoReader {
 public:
  VideoReader(const std::string& path, VideoReaderOptions options);  // RunError
  ~VideoReader();

  const StreamInfo& info() const { return info_; }
  // The next frame in presentation order; false at the end of the stream.
  bool Read(DecodedFrame* out);
  // Before the first Read: seeks to the key frame a first pass found as frame `index` at
  // `pts`, so that the frames read are that one and those after, numbered from `index`.
  // False when the seek lands elsewhere: then open a new reader and read from the start.
  bool StartAt(int64_t index, int64_t pts);
  const DecodeStats& stats() const { return stats_; }
  // RunError if the damage exceeded max_error_rate.
  void CheckErrorRate() const;

 private:
  bool DecodeMore();  // feeds the decoder until frames are pending or the stream ended
  void TakeFrame(AVFrame* frame);
  // The frame's picture in BGR, upright and in the stream's size.
  cv::Mat Convert(const AVFrame* frame);
  void Deliver(cv::Mat image, std::shared_ptr<const AVFrame> source, int64_t pts, int64_t duration,
               bool corrupt, bool pending);
  void RepeatLostBefore(int64_t pts);
  // A decode error (libav's rc, or 0 for damage the decoder concealed): counted, and fatal
  // in strict mode.
  void Fail(int rc, const std::string& what);

  std::string path_;
  VideoReaderOptions options_;
  bool local_file_ = true;
  std::unique_ptr<MediaInterrupt> interrupt_;  // before input_, which calls it
  av::InputPtr input_;
  av::CodecPtr decoder_;
  av::FramePtr frame_ = av::NewFrame();
  av::PacketPtr packet_ = av::NewPacket();
  PictureColour colour_;
  int stream_index_ = -1;
  int rotate_code_ = -1;  // cv::RotateFlags, -1 none
  int64_t frame_ticks_ = 1;
  int64_t last_pts_ = INT64_MIN;
  int64_t seek_pts_ = INT64_MIN;   // after StartAt: earlier frames (leading pictures) dropped
  int coded_w_ = 0, coded_h_ = 0;  // size before rotation of the first frame
  bool flushing_ = false, finished_ = false;
  std::priority_queue<int64_t, std::vector<int64_t>, std::greater<>> sent_pts_;
  cv::Mat last_image_;
  std::shared_ptr<const AVFrame> last_source_;
  bool last_pending_ = false;
  std::deque<DecodedFrame> pending_;
  StreamInfo info_;
  DecodeStats stats_;
};

}  // namespace retarget
