#include "media/video_concat.h"

#include <fmt/format.h>

#include <algorithm>

#include "base/error.h"
#include "media/av_util.h"
#include "media/output_container.h"

namespace retarget {

namespace {

int VideoStreamOf(const AVFormatContext* input, const std::string& path) {
  for (unsigned i = 0; i < input->nb_streams; ++i)
    if (input->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO) return static_cast<int>(i);
  throw RunError(path + ": no video stream");
}

// Whether two parts' streams can follow each other in one stream.
bool SameStream(const AVCodecParameters* a, const AVCodecParameters* b) {
  return a->codec_id == b->codec_id && a->width == b->width && a->height == b->height &&
         a->format == b->format && a->extradata_size == b->extradata_size &&
         (a->extradata_size == 0 ||
          std::equal(a->extradata, a->extradata + a->extradata_size, b->extradata));
}

}  // namespace

VideoPart ProbeVideoPart(const std::string& path, const std::string& tag_key) {
  av::InputPtr input = av::OpenInput(path);
  const int index = VideoStreamOf(input.get(), path);
  const AVStream* stream = input->streams[index];
  VideoPart part;
  part.path = path;
  part.tag = ContainerTag(input.get(), tag_key);
  part.codec = avcodec_get_name(stream->codecpar->codec_id);
  part.width = stream->codecpar->width;
  part.height = stream->codecpar->height;
  part.time_base = {stream->time_base.num, stream->time_base.den};
  av::PacketPtr packet = av::NewPacket();
  while (av_read_frame(input.get(), packet.get()) >= 0) {
    if (packet->stream_index == index && packet->pts != AV_NOPTS_VALUE) {
      if (part.packets == 0) {
        part.first_pts = part.last_pts = packet->pts;
        part.starts_with_key = packet->flags & AV_PKT_FLAG_KEY;
      }
      part.first_pts = std::min(part.first_pts, packet->pts);
      part.last_pts = std::max(part.last_pts, packet->pts);
      ++part.packets;
    }
    av_packet_unref(packet.get());
  }
  return part;
}

int64_t ConcatVideo(const std::vector<std::string>& parts, const std::string& audio_from,
                    const std::string& path, const std::string& name_for_format,
                    const ConcatOptions& options,
                    const std::function<void(const std::string&)>& warn) {
  if (parts.empty()) throw RunError("nothing to join");
  OutputContainer container(path, name_for_format);
  AVFormatContext* output = container.get();
  av::InputPtr first = av::OpenInput(parts.front());
  const AVStream* first_stream = first->streams[VideoStreamOf(first.get(), parts.front())];
  if (avformat_query_codec(output->oformat, first_stream->codecpar->codec_id,
                           FF_COMPLIANCE_NORMAL) != 1)
    throw RunError(fmt::format("{}: the {} container cannot hold {} (use .mkv)", name_for_format,
                               output->oformat->name,
                               avcodec_get_name(first_stream->codecpar->codec_id)));
  AVStream* video = avformat_new_stream(output, nullptr);
  if (!video) throw RunError("avformat_new_stream: out of memory");
  av::Check(avcodec_parameters_copy(video->codecpar, first_stream->codecpar),
            "avcodec_parameters_copy");
  video->codecpar->codec_tag = 0;  // the output container's own
  video->time_base = first_stream->time_base;
  video->avg_frame_rate = first_stream->avg_frame_rate;
  video->r_frame_rate = first_stream->r_frame_rate;
  video->sample_aspect_ratio = first_stream->sample_aspect_ratio;
  AudioRemux audio(audio_from, output, options.audio, options.audio_bitrate_kbps, warn);
  container.WriteHeader(options.faststart);

  av::PacketPtr packet = av::NewPacket();
  int64_t written = 0, last_dts = AV_NOPTS_VALUE;
  for (const std::string& part_path : parts) {
    av::InputPtr part = av::OpenInput(part_path);
    const int index = VideoStreamOf(part.get(), part_path);
    const AVStream* stream = part->streams[index];
    if (!SameStream(first_stream->codecpar, stream->codecpar))
      throw RunError(part_path +
                     ": its video differs from the first part's (codec, size or "
                     "encoder settings); segments of one plan share them");
    while (av_read_frame(part.get(), packet.get()) >= 0) {
      if (packet->stream_index != index) {
        av_packet_unref(packet.get());
        continue;
      }
      av_packet_rescale_ts(packet.get(), stream->time_base, video->time_base);
      packet->stream_index = video->index;
      packet->pos = -1;
      if (last_dts != AV_NOPTS_VALUE && packet->dts != AV_NOPTS_VALUE && packet->dts <= last_dts)
        throw RunError(
            fmt::format("{}: its timestamps do not follow the previous part's", part_path));
      if (packet->dts != AV_NOPTS_VALUE) last_dts = packet->dts;
      audio.WriteUntil(static_cast<double>(packet->pts) * av_q2d(video->time_base));
      av::Check(av_interleaved_write_frame(output, packet.get()),
                name_for_format + ": writing video");
      ++written;
    }
  }
  audio.Finish();
  container.Finish();
  return written;
}

}  // namespace retarget
