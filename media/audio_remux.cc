#include "media/audio_remux.h"

#include <fmt/format.h>

extern "C" {
#include <libavutil/audio_fifo.h>
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
}

#include "base/error.h"

namespace retarget {

struct AudioRemux::Track {
  AVStream* in = nullptr;
  AVStream* out = nullptr;
  bool transcode = false;
  std::string description;
  // Re-encoding only:
  av::CodecPtr decoder, encoder;
  av::SwrPtr resampler;
  AVAudioFifo* fifo = nullptr;
  av::FramePtr decoded = av::NewFrame();
  av::PacketPtr encoded = av::NewPacket();
  int64_t next_pts = AV_NOPTS_VALUE;  // in the encoder's time base (1/sample_rate)

  ~Track() {
    if (fifo) av_audio_fifo_free(fifo);
  }
  // The output stream as a copy of the input's.
  void SetUpCopy(const char* name);
  // Decoder, resampler, FIFO and AAC encoder, and the output stream from the encoder.
  void SetUpAac(const AVFormatContext* output, int bitrate_kbps, const char* name);
};

void AudioRemux::Track::SetUpCopy(const char* name) {
  av::Check(avcodec_parameters_copy(out->codecpar, in->codecpar), "avcodec_parameters_copy");
  out->codecpar->codec_tag = 0;
  out->time_base = in->time_base;
  description = fmt::format("{} copied", name);
}

void AudioRemux::Track::SetUpAac(const AVFormatContext* output, int bitrate_kbps,
                                 const char* name) {
  const AVCodec* dec = avcodec_find_decoder(in->codecpar->codec_id);
  const AVCodec* enc = avcodec_find_encoder(AV_CODEC_ID_AAC);
  if (!dec) throw RunError(fmt::format("no decoder for {}", name));
  if (!enc) throw RunError("no AAC encoder");
  decoder.reset(avcodec_alloc_context3(dec));
  av::Check(avcodec_parameters_to_context(decoder.get(), in->codecpar),
            "avcodec_parameters_to_context");
  decoder->pkt_timebase = in->time_base;
  av::Check(avcodec_open2(decoder.get(), dec, nullptr), "opening the audio decoder");
  AVCodecContext* d = decoder.get();
  if (d->ch_layout.order == AV_CHANNEL_ORDER_UNSPEC || d->ch_layout.nb_channels == 0) {
    const int n = std::max(1, d->ch_layout.nb_channels);
    av_channel_layout_uninit(&d->ch_layout);
    av_channel_layout_default(&d->ch_layout, n);
  }
  encoder.reset(avcodec_alloc_context3(enc));
  AVCodecContext* e = encoder.get();
  e->sample_rate = d->sample_rate;
  av::Check(av_channel_layout_copy(&e->ch_layout, &d->ch_layout), "channel layout");
  e->sample_fmt = enc->sample_fmts ? enc->sample_fmts[0] : AV_SAMPLE_FMT_FLTP;
  e->bit_rate = int64_t(bitrate_kbps) * 1000;
  e->time_base = {1, d->sample_rate};
  if (output->oformat->flags & AVFMT_GLOBALHEADER) e->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av::Check(avcodec_open2(e, enc, nullptr), "opening the AAC encoder");
  SwrContext* swr = nullptr;
  av::Check(swr_alloc_set_opts2(&swr, &e->ch_layout, e->sample_fmt, e->sample_rate, &d->ch_layout,
                                d->sample_fmt, d->sample_rate, 0, nullptr),
            "swr_alloc_set_opts2");
  resampler.reset(swr);
  av::Check(swr_init(swr), "swr_init");
  fifo = av_audio_fifo_alloc(e->sample_fmt, e->ch_layout.nb_channels, 4096);
  if (!fifo) throw RunError("av_audio_fifo_alloc: out of memory");
  av::Check(avcodec_parameters_from_context(out->codecpar, e), "avcodec_parameters_from_context");
  out->time_base = e->time_base;
  description = fmt::format("{} re-encoded to AAC", name);
}

namespace {

// Interleaved by time, or as it comes into a live output (OutputContainer::SetLive flushes
// every packet); the packet's reference is taken either way.
void WritePacket(AVFormatContext* output, AVPacket* packet) {
  if (!(output->flags & AVFMT_FLAG_FLUSH_PACKETS)) {
    av::Check(av_interleaved_write_frame(output, packet), "writing audio");
    return;
  }
  const int rc = av_write_frame(output, packet);
  av_packet_unref(packet);
  av::Check(rc, "writing audio");
}

}  // namespace

AudioRemux::AudioRemux(const std::string& input_path, AVFormatContext* output, AudioMode mode,
                       int aac_bitrate_kbps, Warn warn)
    : input_path_(input_path), output_(output), warn_(std::move(warn)) {
  if (mode == AudioMode::kNone) return;
  try {
    input_ = av::OpenInput(input_path);
  } catch (const std::exception& e) {
    warn_(std::string("audio left out: ") + e.what());
    return;
  }
  for (unsigned i = 0; i < input_->nb_streams; ++i)
    if (input_->streams[i]->codecpar->codec_type != AVMEDIA_TYPE_AUDIO)
      input_->streams[i]->discard = AVDISCARD_ALL;
  AddTracks(input_.get(), mode, aac_bitrate_kbps);
}

AudioRemux::AudioRemux(std::shared_ptr<LivePackets> feed, AVFormatContext* output, AudioMode mode,
                       int aac_bitrate_kbps, Warn warn)
    : output_(output), warn_(std::move(warn)), feed_(std::move(feed)) {
  if (mode == AudioMode::kNone || !feed_ || !feed_->input()) return;
  AddTracks(feed_->input(), mode, aac_bitrate_kbps);
}

void AudioRemux::AddTracks(const AVFormatContext* input, AudioMode mode, int aac_bitrate_kbps) {
  AVFormatContext* output = output_;
  track_of_input_.assign(input->nb_streams, -1);
  for (unsigned i = 0; i < input->nb_streams; ++i) {
    AVStream* in = input->streams[i];
    if (in->codecpar->codec_type != AVMEDIA_TYPE_AUDIO) continue;
    const char* name = avcodec_get_name(in->codecpar->codec_id);
    auto track = std::make_unique<Track>();
    track->in = in;
    try {
      // 0: refused; negative: the muxer does not say (mpegts, nut), and takes it.
      const bool fits =
          avformat_query_codec(output->oformat, in->codecpar->codec_id, FF_COMPLIANCE_NORMAL) != 0;
      track->transcode =
          mode == AudioMode::kAac ? in->codecpar->codec_id != AV_CODEC_ID_AAC : !fits;
      track->out = avformat_new_stream(output, nullptr);
      if (!track->out) throw RunError("avformat_new_stream: out of memory");
      if (track->transcode)
        track->SetUpAac(output, aac_bitrate_kbps, name);
      else
        track->SetUpCopy(name);
      track_of_input_[i] = static_cast<int>(tracks_.size());
      tracks_.push_back(std::move(track));
    } catch (const std::exception& e) {
      // A stream already added to the output cannot be removed; an unusable one means
      // no audio at all rather than a broken track.
      if (track->out) {
        Disable(fmt::format("audio stream {} ({}): {}", i, name, e.what()));
        return;
      }
      warn_(fmt::format("audio stream {} ({}) left out: {}", i, name, e.what()));
    }
  }
}

AudioRemux::~AudioRemux() = default;

std::string AudioRemux::Describe() const {
  if (tracks_.empty()) return "no audio";
  std::vector<std::string> parts;
  for (const auto& t : tracks_) parts.push_back(t->description);
  std::string out =
      fmt::format("{} audio stream{}: ", tracks_.size(), tracks_.size() == 1 ? "" : "s");
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? ", " : "") + parts[i];
  return out;
}

void AudioRemux::Disable(const std::string& why) {
  if (!disabled_) warn_("audio stopped: " + why);
  disabled_ = true;
}

void AudioRemux::WriteUntil(double seconds) {
  if (disabled_ || tracks_.empty()) return;
  try {
    Pump(seconds + 0.5);
  } catch (const std::exception& e) {
    Disable(e.what());
  }
}

namespace {

// Sends `frame` (nullptr: flush) to the encoder and writes what comes out.
void EncodeAudio(AVCodecContext* encoder, AVFrame* frame, AVPacket* packet, AVStream* out,
                 AVFormatContext* output) {
  int rc = avcodec_send_frame(encoder, frame);
  if (rc == AVERROR_EOF) return;
  av::Check(rc, "encoding audio");
  while ((rc = avcodec_receive_packet(encoder, packet)) == 0) {
    av_packet_rescale_ts(packet, encoder->time_base, out->time_base);
    packet->stream_index = out->index;
    WritePacket(output, packet);
  }
  if (rc != AVERROR(EAGAIN) && rc != AVERROR_EOF) av::Check(rc, "encoding audio");
}

// Moves whole encoder frames from the fifo to the encoder (all of it when `drain`).
void DrainFifo(AVAudioFifo* fifo, AVCodecContext* encoder, int64_t* next_pts, AVPacket* packet,
               AVStream* out, AVFormatContext* output, bool drain) {
  const int frame_size = encoder->frame_size > 0 ? encoder->frame_size : 1024;
  while (av_audio_fifo_size(fifo) >= frame_size || (drain && av_audio_fifo_size(fifo) > 0)) {
    const int n = std::min(frame_size, av_audio_fifo_size(fifo));
    av::FramePtr frame = av::NewFrame();
    frame->nb_samples = n;
    frame->format = encoder->sample_fmt;
    frame->sample_rate = encoder->sample_rate;
    av::Check(av_channel_layout_copy(&frame->ch_layout, &encoder->ch_layout), "channel layout");
    av::Check(av_frame_get_buffer(frame.get(), 0), "av_frame_get_buffer");
    if (av_audio_fifo_read(fifo, reinterpret_cast<void**>(frame->data), n) < n)
      throw RunError("audio fifo underrun");
    frame->pts = *next_pts;
    *next_pts += n;
    EncodeAudio(encoder, frame.get(), packet, out, output);
  }
}

// Resamples `decoded` (nullptr: the resampler's tail) into the fifo.
void Resample(SwrContext* swr, AVFrame* decoded, AVCodecContext* encoder, AVAudioFifo* fifo) {
  const int in_samples = decoded ? decoded->nb_samples : 0;
  const int capacity = swr_get_out_samples(swr, in_samples);
  if (capacity <= 0) return;
  uint8_t** buffer = nullptr;
  av::Check(av_samples_alloc_array_and_samples(&buffer, nullptr, encoder->ch_layout.nb_channels,
                                               capacity, encoder->sample_fmt, 0),
            "av_samples_alloc");
  const int got = swr_convert(
      swr, buffer, capacity,
      decoded ? const_cast<const uint8_t**>(decoded->extended_data) : nullptr, in_samples);
  int rc = got;
  if (got > 0) rc = av_audio_fifo_write(fifo, reinterpret_cast<void**>(buffer), got);
  av_freep(&buffer[0]);
  av_freep(&buffer);
  av::Check(rc, "resampling audio");
}

}  // namespace

bool AudioRemux::ReadPacket() {
  if (feed_) return feed_->Pop(packet_.get());  // none now; more may come
  if (av_read_frame(input_.get(), packet_.get()) >= 0) return true;
  ended_ = true;
  return false;
}

void AudioRemux::Pump(double limit_s) {
  while (!ended_) {
    if (!holding_) {
      if (!ReadPacket()) break;
      holding_ = true;
    }
    const int index = packet_->stream_index;
    const int t = index < static_cast<int>(track_of_input_.size()) ? track_of_input_[index] : -1;
    if (t < 0) {
      av_packet_unref(packet_.get());
      holding_ = false;
      continue;
    }
    Track& track = *tracks_[t];
    const int64_t ts = packet_->dts != AV_NOPTS_VALUE ? packet_->dts : packet_->pts;
    if (ts != AV_NOPTS_VALUE && double(ts) * av_q2d(track.in->time_base) > limit_s) return;
    holding_ = false;
    if (!track.transcode) {
      av_packet_rescale_ts(packet_.get(), track.in->time_base, track.out->time_base);
      packet_->stream_index = track.out->index;
      packet_->pos = -1;
      WritePacket(output_, packet_.get());  // takes the packet's reference
      continue;
    }
    int rc = avcodec_send_packet(track.decoder.get(), packet_.get());
    av_packet_unref(packet_.get());
    if (rc < 0 && rc != AVERROR(EAGAIN)) continue;  // a damaged audio packet: skip it
    while ((rc = avcodec_receive_frame(track.decoder.get(), track.decoded.get())) == 0) {
      if (track.next_pts == AV_NOPTS_VALUE) {
        const int64_t start = track.decoded->best_effort_timestamp;
        track.next_pts = start == AV_NOPTS_VALUE
                             ? 0
                             : av_rescale_q(start, track.in->time_base, track.encoder->time_base);
      }
      Resample(track.resampler.get(), track.decoded.get(), track.encoder.get(), track.fifo);
      av_frame_unref(track.decoded.get());
      DrainFifo(track.fifo, track.encoder.get(), &track.next_pts, track.encoded.get(), track.out,
                output_, false);
    }
  }
}

void AudioRemux::Finish() {
  if (disabled_ || tracks_.empty()) return;
  try {
    Pump(1e300);
    for (auto& t : tracks_) {
      if (!t->transcode) continue;
      avcodec_send_packet(t->decoder.get(), nullptr);
      while (avcodec_receive_frame(t->decoder.get(), t->decoded.get()) == 0) {
        Resample(t->resampler.get(), t->decoded.get(), t->encoder.get(), t->fifo);
        av_frame_unref(t->decoded.get());
      }
      Resample(t->resampler.get(), nullptr, t->encoder.get(), t->fifo);
      if (t->next_pts == AV_NOPTS_VALUE) t->next_pts = 0;
      DrainFifo(t->fifo, t->encoder.get(), &t->next_pts, t->encoded.get(), t->out, output_, true);
      EncodeAudio(t->encoder.get(), nullptr, t->encoded.get(), t->out, output_);
    }
  } catch (const std::exception& e) {
    Disable(e.what());
  }
}

}  // namespace retarget
