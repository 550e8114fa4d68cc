#include "media/video_writer.h"

#include <fmt/format.h>

extern "C" {
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
}

#include "base/error.h"
#include "media/media_url.h"

namespace retarget {
namespace {

AVRational ToAv(Rational r) { return {r.num, r.den}; }

bool Supports(const AVCodec* codec, AVPixelFormat format) {
  if (!codec->pix_fmts) return true;
  for (const AVPixelFormat* p = codec->pix_fmts; *p != AV_PIX_FMT_NONE; ++p)
    if (*p == format) return true;
  return false;
}

}  // namespace

VideoWriter::VideoWriter(const std::string& path, const std::string& name_for_format,
                         const StreamInfo& input, VideoWriterOptions options, Warn warn)
    : path_(path),
      name_(name_for_format),
      input_(input),
      options_(options),
      warn_(std::move(warn)) {
  container_ = std::make_unique<OutputContainer>(path_, name_, options_.format);
  output_ = container_->get();
  if (!IsLocalOutput(name_, options_.format)) container_->SetLive();
  // A device that takes only raw pictures (v4l2) gets them.
  if (output_->oformat->video_codec == AV_CODEC_ID_RAWVIDEO &&
      avformat_query_codec(output_->oformat, AV_CODEC_ID_H264, FF_COMPLIANCE_NORMAL) != 1)
    options_.codec = VideoCodec::kRaw;
  const bool lossless = options_.codec == VideoCodec::kFfv1;
  const AVPixelFormat pix_fmt = lossless ? AV_PIX_FMT_BGR0 : AV_PIX_FMT_YUV420P;
  const AVCodec* codec = FindEncoder(pix_fmt);
  width_ = lossless ? input.width : input.width & ~1;
  height_ = lossless ? input.height : input.height & ~1;
  if (width_ < 2 || height_ < 2)
    throw RunError(fmt::format("cannot encode frames of {}x{}", input.width, input.height));
  if (width_ != input.width || height_ != input.height)
    warn_(fmt::format("odd frame size {}x{}: the output is {}x{} (yuv420p needs even sizes)",
                      input.width, input.height, width_, height_));
  OpenEncoder(codec, pix_fmt);
  AddVideoStream();
  audio_ = options_.live_audio
               ? std::make_unique<AudioRemux>(options_.live_audio, output_, options_.audio,
                                              options_.audio_bitrate_kbps, warn_)
               : std::make_unique<AudioRemux>(input.path, output_, options_.audio,
                                              options_.audio_bitrate_kbps, warn_);
  sws_ = NewConverter(input.width, input.height);
  frame_->format = pix_fmt;
  frame_->width = input.width;  // converted at full size, then the encoder's size is used
  frame_->height = input.height;
  av::Check(av_frame_get_buffer(frame_.get(), 0), "av_frame_get_buffer");
  WriteHeader();
}

const AVCodec* VideoWriter::FindEncoder(AVPixelFormat pix_fmt) {
  const char* codec_name = options_.codec == VideoCodec::kFfv1  ? "ffv1"
                           : options_.codec == VideoCodec::kRaw ? "rawvideo"
                                                                : "libx264";
  const AVCodec* codec = avcodec_find_encoder_by_name(codec_name);
  if (!codec) throw RunError(fmt::format("encoder {} is not available in this FFmpeg", codec_name));
  // 0: refused; negative: the muxer does not say (mpegts, nut), and takes it.
  if (avformat_query_codec(output_->oformat, codec->id, FF_COMPLIANCE_NORMAL) == 0)
    throw RunError(fmt::format("{}: the {} container cannot hold {} (use .mkv)", name_,
                               output_->oformat->name, codec_name));
  if (!Supports(codec, pix_fmt))
    throw RunError(
        fmt::format("encoder {} does not take {}", codec_name, av_get_pix_fmt_name(pix_fmt)));
  return codec;
}

void VideoWriter::OpenEncoder(const AVCodec* codec, AVPixelFormat pix_fmt) {
  const StreamInfo& input = input_;
  const bool lossless = options_.codec == VideoCodec::kFfv1;
  encoder_.reset(avcodec_alloc_context3(codec));
  if (!encoder_) throw RunError("avcodec_alloc_context3: out of memory");
  AVCodecContext* e = encoder_.get();
  e->width = width_;
  e->height = height_;
  e->pix_fmt = pix_fmt;
  e->time_base = ToAv(input.time_base);
  if (input.frame_rate.valid()) e->framerate = ToAv(input.frame_rate);
  e->sample_aspect_ratio = ToAv(input.sample_aspect);
  e->thread_count = options_.threads;
  if (lossless) {
    e->color_range = AVCOL_RANGE_JPEG;
    e->colorspace = AVCOL_SPC_RGB;
    av_opt_set_int(e->priv_data, "level", 3, 0);
    av_opt_set_int(e->priv_data, "slicecrc", 1, 0);
    e->gop_size = 1;
  } else {
    e->color_range = input.color.range == AVCOL_RANGE_JPEG ? AVCOL_RANGE_JPEG : AVCOL_RANGE_MPEG;
    e->colorspace = static_cast<AVColorSpace>(input.color.matrix);
    e->color_primaries = static_cast<AVColorPrimaries>(input.color.primaries);
    e->color_trc = static_cast<AVColorTransferCharacteristic>(input.color.transfer);
  }
  if (options_.codec == VideoCodec::kH264) {
    if (options_.zero_latency) {
      av::Check(av_opt_set(e->priv_data, "tune", "zerolatency", 0), "libx264 tune");
      e->max_b_frames = 0;
    }
    av::Check(av_opt_set(e->priv_data, "preset", options_.preset.c_str(), 0),
              "libx264 preset '" + options_.preset + "'");
    av::Check(av_opt_set_double(e->priv_data, "crf", options_.crf, 0), "libx264 crf");
  }
  if (output_->oformat->flags & AVFMT_GLOBALHEADER) e->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av::Check(avcodec_open2(e, codec, nullptr), fmt::format("avcodec_open2({})", codec->name));
}

void VideoWriter::AddVideoStream() {
  const AVCodecContext* e = encoder_.get();
  stream_ = avformat_new_stream(output_, nullptr);
  if (!stream_) throw RunError("avformat_new_stream: out of memory");
  av::Check(avcodec_parameters_from_context(stream_->codecpar, e),
            "avcodec_parameters_from_context");
  stream_->time_base = e->time_base;
  stream_->sample_aspect_ratio = e->sample_aspect_ratio;
  if (input_.frame_rate.valid()) {
    stream_->avg_frame_rate = ToAv(input_.frame_rate);
    stream_->r_frame_rate = ToAv(input_.frame_rate);
  }
}

void VideoWriter::WriteHeader() {
  container_->WriteHeader(options_.faststart, options_.tags);
  header_written_ = true;
}

VideoWriter::~VideoWriter() = default;

std::string VideoWriter::Describe() const {
  const std::string video =
      options_.codec == VideoCodec::kFfv1 ? fmt::format("ffv1 {}x{} lossless", width_, height_)
      : options_.codec == VideoCodec::kRaw
          ? fmt::format("raw yuv420p {}x{}", width_, height_)
          : fmt::format("h264 {}x{} crf {} {}{}", width_, height_, options_.crf, options_.preset,
                        options_.zero_latency ? " zerolatency" : "");
  return video + ", " + audio_->Describe();
}

namespace {
// The YCbCr matrix swscale uses for `matrix` (what the decoder converted with).
int SwsMatrix(int matrix) {
  return matrix == AVCOL_SPC_UNSPECIFIED || matrix == AVCOL_SPC_RGB ? SWS_CS_DEFAULT : matrix;
}
}  // namespace

av::SwsPtr VideoWriter::NewConverter(int width, int height) const {
  const AVCodecContext* e = encoder_.get();
  const bool lossless = e->pix_fmt == AV_PIX_FMT_BGR0;
  // swscale's unscaled BGR->yuv420p shortcut always writes limited range: full range takes
  // the general path (SWS_ACCURATE_RND avoids the shortcut).
  const int flags =
      SWS_BILINEAR | (!lossless && e->color_range == AVCOL_RANGE_JPEG ? SWS_ACCURATE_RND : 0);
  av::SwsPtr sws(sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, e->pix_fmt, flags,
                                nullptr, nullptr, nullptr));
  if (!sws) throw RunError("sws_getContext: cannot convert BGR to the encoder's format");
  if (!lossless)
    sws_setColorspaceDetails(sws.get(), sws_getCoefficients(SWS_CS_DEFAULT), 1,
                             sws_getCoefficients(SwsMatrix(input_.color.matrix)),
                             e->color_range == AVCOL_RANGE_JPEG, 0, 1 << 16, 1 << 16);
  return sws;
}

bool VideoWriter::Takes(const AVFrame* source) const {
  const AVCodecContext* e = encoder_.get();
  return source && source->format == e->pix_fmt && source->width == input_.width &&
         source->height == input_.height &&
         (source->color_range == AVCOL_RANGE_JPEG) == (e->color_range == AVCOL_RANGE_JPEG) &&
         SwsMatrix(source->colorspace) == SwsMatrix(input_.color.matrix);
}

// What ConvertRect converts for `rect`: from even corners (a 4:2:0 chroma sample covers 2x2)
// over a size rounded up to 16 px so that the converter is seldom made anew.
cv::Rect VideoWriter::RectConverted(cv::Rect rect) const {
  rect &= cv::Rect(0, 0, input_.width, input_.height);
  if (rect.empty()) return {};
  const int x = rect.x & ~1, y = rect.y & ~1;
  return {x, y, std::min((rect.br().x - x + 15) & ~15, input_.width - x),
          std::min((rect.br().y - y + 15) & ~15, input_.height - y)};
}

cv::Rect VideoWriter::Reads(const AVFrame* source, cv::Rect changed) const {
  return Takes(source) ? RectConverted(changed) : cv::Rect(0, 0, input_.width, input_.height);
}

// Converts `rect` of `bgr` (RectConverted's) into frame_.
void VideoWriter::ConvertRect(const cv::Mat& bgr, cv::Rect rect) {
  rect = RectConverted(rect);
  if (rect.empty()) return;
  const int x = rect.x, y = rect.y, w = rect.width, h = rect.height;
  const int format = frame_->format;
  if (!rect_sws_ || rect_size_ != cv::Size(w, h)) {
    rect_sws_ = NewConverter(w, h);
    rect_size_ = {w, h};
    rect_frame_ = av::NewFrame();
    rect_frame_->format = format, rect_frame_->width = w, rect_frame_->height = h;
    av::Check(av_frame_get_buffer(rect_frame_.get(), 0), "av_frame_get_buffer");
  }
  const uint8_t* src[4] = {bgr.ptr(y) + 3 * x, nullptr, nullptr, nullptr};
  const int src_stride[4] = {static_cast<int>(bgr.step), 0, 0, 0};
  // Into a frame of its own, then into place plane by plane: swscale's packed-to-packed
  // shortcut converts whole rows, past the rectangle, when the two strides are in the ratio of
  // the pixels' sizes (BGR into a lossless output's BGR0).
  sws_scale(rect_sws_.get(), src, src_stride, 0, h, rect_frame_->data, rect_frame_->linesize);
  auto at = av::PlanesAt(format, frame_->data, frame_->linesize, x, y);
  const uint8_t* from[4] = {rect_frame_->data[0], rect_frame_->data[1], rect_frame_->data[2],
                            rect_frame_->data[3]};
  av_image_copy(at.data(), frame_->linesize, from, rect_frame_->linesize,
                static_cast<AVPixelFormat>(format), w, h);
}

void VideoWriter::Write(const cv::Mat& bgr, int64_t pts, int64_t duration, const AVFrame* source,
                        cv::Rect changed) {
  if (finished_) throw RunError("VideoWriter::Write after Finish");
  if (bgr.type() != CV_8UC3 || bgr.cols != input_.width || bgr.rows != input_.height)
    throw RunError(fmt::format("encode: frame of {}x{} where {}x{} was announced", bgr.cols,
                               bgr.rows, input_.width, input_.height));
  av::Check(av_frame_make_writable(frame_.get()), "av_frame_make_writable");
  if (Takes(source)) {
    av::Check(av_frame_copy(frame_.get(), source), "av_frame_copy");
    ConvertRect(bgr, changed);
  } else {
    const uint8_t* src[4] = {bgr.data, nullptr, nullptr, nullptr};
    const int src_stride[4] = {static_cast<int>(bgr.step), 0, 0, 0};
    sws_scale(sws_.get(), src, src_stride, 0, bgr.rows, frame_->data, frame_->linesize);
  }
  // The encoder reads width_ x height_ from the top-left corner: the odd column/row is cut.
  frame_->width = width_;
  frame_->height = height_;
  frame_->pts = pts;
  frame_->pkt_duration = duration;
  durations_[pts] = duration;
  av::Check(avcodec_send_frame(encoder_.get(), frame_.get()), "encoding video");
  frame_->width = input_.width;
  frame_->height = input_.height;
  ++frames_;
  Drain(false);
  audio_->WriteUntil(double(pts) * input_.time_base.value());
}

void VideoWriter::Drain(bool flushing) {
  int rc;
  while ((rc = avcodec_receive_packet(encoder_.get(), packet_.get())) == 0) {
    if (auto it = durations_.find(packet_->pts); it != durations_.end()) {
      if (packet_->duration <= 0) packet_->duration = it->second;
      durations_.erase(it);
    }
    av_packet_rescale_ts(packet_.get(), encoder_->time_base, stream_->time_base);
    packet_->stream_index = stream_->index;
    container_->Write(packet_.get(), "video");
  }
  if (rc == AVERROR_EOF && flushing) return;
  if (rc != AVERROR(EAGAIN)) av::Check(rc, "encoding video");
}

void VideoWriter::Finish() {
  if (finished_) return;
  finished_ = true;
  av::Check(avcodec_send_frame(encoder_.get(), nullptr), "flushing the video encoder");
  Drain(true);
  audio_->Finish();
  container_->Finish();
}

}  // namespace retarget
