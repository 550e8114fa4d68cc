#include "media/video_reader.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavutil/display.h>
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <cmath>
#include <thread>

#include "base/error.h"

namespace retarget {
namespace {

// Decoder threads when none are asked for: one per four cores. The decoder always runs
// beside the encoder and the stages, which keep the cores busy; FFmpeg's own choice (frame
// threads on every core) only adds their overhead: on 2 cores, 0.6 ms of CPU a 720p frame
// more than one thread, and no sooner done.
int AutomaticDecoderThreads() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / 4);
}

// The clockwise rotation FFmpeg's -autorotate applies for a display matrix, in degrees
// (0, 90, 180 or 270), or -1 for an angle that is not a multiple of 90.
int DisplayRotation(const AVStream* stream) {
  const uint8_t* matrix = av_stream_get_side_data(stream, AV_PKT_DATA_DISPLAYMATRIX, nullptr);
  if (!matrix) return 0;
  double theta = -av_display_rotation_get(reinterpret_cast<const int32_t*>(matrix));
  if (std::isnan(theta)) return 0;
  theta -= 360.0 * std::floor(theta / 360.0 + 0.9 / 360.0);
  for (int r : {0, 90, 180, 270, 360})
    if (std::fabs(theta - r) < 1.0) return r % 360;
  return -1;
}

Rational ToRational(AVRational r) { return {r.num, r.den}; }

}  // namespace

VideoReader::VideoReader(const std::string& path, VideoReaderOptions options)
    : path_(path), options_(options) {
  const InputSpec spec{path, options_.format, options_.format_options};
  local_file_ = IsLocalFile(spec);
  interrupt_ = std::make_unique<MediaInterrupt>(options_.cancel, options_.stall_timeout_s);
  input_ = av::OpenInput(spec, interrupt_.get());
  stream_index_ = av_find_best_stream(input_.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (stream_index_ < 0) throw RunError(path + ": no video stream");
  AVStream* stream = input_->streams[stream_index_];
  const AVCodecParameters* par = stream->codecpar;
  const AVCodec* codec = avcodec_find_decoder(par->codec_id);
  if (!codec)
    throw RunError(par->codec_id == AV_CODEC_ID_NONE
                       ? path + ": unsupported video codec (FFmpeg does not know it)"
                       : fmt::format("{}: unsupported video codec '{}' (no decoder in this FFmpeg)",
                                     path, avcodec_get_name(par->codec_id)));
  if (par->width <= 0 || par->height <= 0)
    throw RunError(path + ": the video stream has no frame size");
  const double megapixels = double(par->width) * par->height / 1e6;
  if (megapixels > options_.max_megapixels)
    throw RunError(fmt::format("{}: frames of {}x{} are larger than decode.max_megapixels = {}",
                               path, par->width, par->height, options_.max_megapixels));

  decoder_.reset(avcodec_alloc_context3(codec));
  if (!decoder_) throw RunError("avcodec_alloc_context3: out of memory");
  av::Check(avcodec_parameters_to_context(decoder_.get(), par),
            "avcodec_parameters_to_context(" + path + ")");
  decoder_->pkt_timebase = stream->time_base;
  decoder_->thread_count = options_.threads > 0 ? options_.threads : AutomaticDecoderThreads();
  if (options_.skim) decoder_->skip_loop_filter = AVDISCARD_ALL;
  av::Check(avcodec_open2(decoder_.get(), codec, nullptr),
            fmt::format("avcodec_open2({})", codec->name));

  const int rotation = DisplayRotation(stream);
  info_.path = path;
  info_.codec = codec->name;
  info_.container = input_->iformat->name;
  info_.time_base = ToRational(stream->time_base);
  AVRational rate = stream->avg_frame_rate;
  if (rate.num <= 0 || rate.den <= 0) rate = stream->r_frame_rate;
  if (rate.num > 0 && rate.den > 0) info_.frame_rate = ToRational(rate);
  frame_ticks_ = rate.num > 0 && rate.den > 0
                     ? std::max<int64_t>(1, av_rescale_q(1, av_inv_q(rate), stream->time_base))
                     : 1;
  AVRational sar = av_guess_sample_aspect_ratio(input_.get(), stream, nullptr);
  if (sar.num <= 0 || sar.den <= 0) sar = {1, 1};
  info_.rotation_deg = rotation < 0 ? 0 : rotation;
  const bool quarter = info_.rotation_deg == 90 || info_.rotation_deg == 270;
  info_.width = quarter ? par->height : par->width;
  info_.height = quarter ? par->width : par->height;
  info_.sample_aspect = quarter ? Rational{sar.den, sar.num} : ToRational(sar);
  rotate_code_ = info_.rotation_deg == 90    ? cv::ROTATE_90_CLOCKWISE
                 : info_.rotation_deg == 180 ? cv::ROTATE_180
                 : info_.rotation_deg == 270 ? cv::ROTATE_90_COUNTERCLOCKWISE
                                             : -1;
  info_.frames_expected = stream->nb_frames;
  if (stream->duration != AV_NOPTS_VALUE)
    info_.duration_s = double(stream->duration) * av_q2d(stream->time_base);
  else if (input_->duration != AV_NOPTS_VALUE)
    info_.duration_s = double(input_->duration) / AV_TIME_BASE;
  info_.start_pts = stream->start_time == AV_NOPTS_VALUE ? 0 : stream->start_time;
  info_.color = {par->color_range, par->color_space, par->color_primaries, par->color_trc};
  coded_w_ = par->width;
  coded_h_ = par->height;
  if (rotation < 0)
    stats_.rotation_note = "its display rotation is not a multiple of 90 degrees and is ignored";
  // Streams other than the video are not decoded here; a live input's audio is handed on.
  for (unsigned i = 0; i < input_->nb_streams; ++i)
    if (static_cast<int>(i) != stream_index_ &&
        !(options_.live_audio && input_->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_AUDIO))
      input_->streams[i]->discard = AVDISCARD_ALL;
  if (options_.live_audio) options_.live_audio->SetInput(input_.get());
}

VideoReader::~VideoReader() = default;

void VideoReader::Fail(int rc, const std::string& what) {
  ++stats_.decode_errors;
  if (options_.strict)
    throw RunError(fmt::format("{}: {} at frame {} (decode.strict){}", path_, what, stats_.frames,
                               rc < 0 ? ": " + av::ErrorText(rc) : ""));
}

bool VideoReader::Read(DecodedFrame* out) {
  while (pending_.empty()) {
    if (finished_ || !DecodeMore()) return false;
  }
  *out = std::move(pending_.front());
  pending_.pop_front();
  return true;
}

bool VideoReader::StartAt(int64_t index, int64_t pts) {
  if (av_seek_frame(input_.get(), stream_index_, pts, AVSEEK_FLAG_BACKWARD) < 0) return false;
  avcodec_flush_buffers(decoder_.get());
  sent_pts_ = {};
  seek_pts_ = pts;
  stats_.frames = index;
  while (pending_.empty())
    if (finished_ || !DecodeMore()) return false;
  return pending_.front().pts == pts;
}

bool VideoReader::DecodeMore() {
  for (;;) {
    const int rc = avcodec_receive_frame(decoder_.get(), frame_.get());
    if (rc == 0) {
      TakeFrame(frame_.get());
      av_frame_unref(frame_.get());
      return true;
    }
    if (rc == AVERROR_EOF) {
      if (stats_.decode_errors > 0) RepeatLostBefore(INT64_MAX);
      finished_ = true;
      if (info_.frames_expected > 0 && stats_.frames < info_.frames_expected &&
          !stats_.ended_early && !stats_.stopped && !stats_.stalled) {
        stats_.ended_early = true;
        stats_.end_note = fmt::format("the container announced {} frames, {} were decodable",
                                      info_.frames_expected, stats_.frames);
      }
      return !pending_.empty();
    }
    if (rc != AVERROR(EAGAIN)) {
      Fail(rc, "decode error");
      if (flushing_) {  // a decoder failing while flushing has nothing more to give
        finished_ = true;
        return !pending_.empty();
      }
      continue;
    }
    // The decoder wants input.
    if (flushing_) {  // should not happen: EAGAIN after a flush packet
      finished_ = true;
      return !pending_.empty();
    }
    const int read = av_read_frame(input_.get(), packet_.get());
    if (read >= 0) interrupt_->Touch();
    if (read < 0 && interrupt_->cancelled()) {
      stats_.stopped = true;  // a clean end: what was read is delivered
    } else if (read < 0 && interrupt_->stalled()) {
      stats_.stalled = true;  // ended there: what was read is delivered
    } else if (read < 0 && read != AVERROR_EOF) {
      stats_.ended_early = true;
      stats_.end_note = "reading stopped: " + av::ErrorText(read);
    }
    if (read < 0) {
      const av::Mp4Layout layout = local_file_ ? av::ScanMp4(path_) : av::Mp4Layout{};
      if (layout.truncated && !stats_.ended_early) {
        stats_.ended_early = true;
        stats_.end_note = "the file ends inside its '" + layout.cut_box + "' box";
      }
      avcodec_send_packet(decoder_.get(), nullptr);
      flushing_ = true;
      continue;
    }
    if (packet_->stream_index != stream_index_) {
      if (options_.live_audio &&
          input_->streams[packet_->stream_index]->codecpar->codec_type == AVMEDIA_TYPE_AUDIO)
        options_.live_audio->Push(packet_.get());
      av_packet_unref(packet_.get());
      continue;
    }
    if (packet_->flags & AV_PKT_FLAG_CORRUPT) {
      ++stats_.decode_errors;
      if (!stats_.ended_early) {
        stats_.ended_early = true;
        stats_.end_note = "a packet is cut short";
      }
    }
    if (packet_->pts != AV_NOPTS_VALUE && !(packet_->flags & AV_PKT_FLAG_DISCARD))
      sent_pts_.push(packet_->pts);
    const int sent = avcodec_send_packet(decoder_.get(), packet_.get());
    av_packet_unref(packet_.get());
    if (sent < 0 && sent != AVERROR(EAGAIN)) Fail(sent, "decode error");
  }
}

void VideoReader::TakeFrame(AVFrame* frame) {
  int64_t pts = frame->best_effort_timestamp;
  if (pts != AV_NOPTS_VALUE && pts < seek_pts_) return;  // before the key frame sought
  const bool damaged = frame->decode_error_flags != 0 || (frame->flags & AV_FRAME_FLAG_CORRUPT);
  if (pts != AV_NOPTS_VALUE) {
    if (stats_.decode_errors > 0) RepeatLostBefore(pts);
    if (!sent_pts_.empty() && sent_pts_.top() == pts) sent_pts_.pop();
  }
  if (pts == AV_NOPTS_VALUE) {
    pts = last_pts_ == INT64_MIN ? 0 : last_pts_ + frame_ticks_;
    ++stats_.pts_fixed;
  } else if (last_pts_ != INT64_MIN && pts <= last_pts_) {
    pts = last_pts_ + 1;
    ++stats_.pts_fixed;
  }
  // The decoder may conceal damage without returning an error (with frame threads, often it
  // does): a damaged frame is a decode error all the same, fatal in strict mode.
  if (damaged) Fail(0, "damage");
  // The picture as decoded, for an encoder that can take it: when Convert neither turns nor
  // resizes it.
  std::shared_ptr<const AVFrame> source;
  if (options_.keep_source && rotate_code_ < 0 && frame->width == info_.width &&
      frame->height == info_.height)
    source = av::FramePtr(av_frame_clone(frame));
  const bool wanted = !options_.picture_wanted || options_.picture_wanted(stats_.frames, pts);
  const bool pending = wanted && source && options_.colour_on_demand;
  Deliver(!wanted   ? cv::Mat()
          : pending ? PictureColour::Image(*frame)
                    : Convert(frame),
          std::move(source), pts, frame->pkt_duration > 0 ? frame->pkt_duration : 0, damaged,
          pending);
  pending_.back().key = frame->key_frame;
}

void VideoReader::RepeatLostBefore(int64_t pts) {
  while (!sent_pts_.empty() && sent_pts_.top() < pts) {
    const int64_t lost = sent_pts_.top();
    sent_pts_.pop();
    // (Counted even when the pictures are not wanted, so frame numbers stay the decoder's.)
    if (last_pts_ == INT64_MIN || lost <= last_pts_) continue;
    ++stats_.repeated;
    // A picture whose colours are still to come is not shared: each frame converts its own.
    Deliver(last_pending_ ? PictureColour::Image(*last_source_) : last_image_, last_source_, lost,
            frame_ticks_, true, last_pending_);
  }
}

void VideoReader::Deliver(cv::Mat image, std::shared_ptr<const AVFrame> source, int64_t pts,
                          int64_t duration, bool corrupt, bool pending) {
  last_pts_ = pts;
  last_image_ = image;
  last_source_ = source;
  last_pending_ = pending;
  ++stats_.frames;
  if (corrupt) ++stats_.corrupt;
  pending_.push_back({std::move(image), pending, std::move(source), pts, duration, corrupt});
}

cv::Mat VideoReader::Convert(const AVFrame* frame) {
  if (frame->format < 0 || frame->width <= 0 || frame->height <= 0)
    throw RunError(fmt::format("{}: frame {} has no picture format", path_, stats_.frames));
  if (double(frame->width) * frame->height / 1e6 > options_.max_megapixels)
    throw RunError(fmt::format("{}: frame {} is {}x{}, larger than decode.max_megapixels", path_,
                               stats_.frames, frame->width, frame->height));
  cv::Mat picture = colour_.Whole(*frame);
  if (rotate_code_ >= 0) cv::rotate(picture, picture, rotate_code_);
  if (picture.cols != info_.width || picture.rows != info_.height) {
    // A size change mid-stream: fit the picture into the first frame's size, letterboxed.
    ++stats_.resized;
    const double scale =
        std::min(double(info_.width) / picture.cols, double(info_.height) / picture.rows);
    cv::Mat scaled;
    cv::resize(picture, scaled,
               cv::Size(std::max(1, int(std::lround(picture.cols * scale))),
                        std::max(1, int(std::lround(picture.rows * scale)))),
               0, 0, cv::INTER_AREA);
    cv::Mat boxed(info_.height, info_.width, picture.type(), cv::Scalar::all(0));
    scaled.copyTo(boxed(cv::Rect((info_.width - scaled.cols) / 2, (info_.height - scaled.rows) / 2,
                                 scaled.cols, scaled.rows)));
    picture = boxed;
  }
  return picture;
}

void VideoReader::CheckErrorRate() const {
  if (stats_.frames == 0) return;
  const double rate = double(stats_.corrupt) / double(stats_.frames);
  if (rate > options_.max_error_rate)
    throw RunError(fmt::format(
        "{}: {} of {} frames are damaged ({:.0f}%), more than decode.max_error_rate = {}", path_,
        stats_.corrupt, stats_.frames, rate * 100, options_.max_error_rate));
}

}  // namespace retarget
