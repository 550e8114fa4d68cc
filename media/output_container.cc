#include "media/output_container.h"

#include "base/error.h"
#include "media/media_url.h"

namespace retarget {

OutputContainer::OutputContainer(const std::string& path, const std::string& name_for_format,
                                 const std::string& format)
    : path_(path), name_(name_for_format) {
  if (!format.empty()) {
    RegisterDevices();
    av::Check(avformat_alloc_output_context2(&context_, nullptr, format.c_str(), name_.c_str()),
              "--output-format " + format + ": FFmpeg has no such container or device");
  } else {
    av::Check(avformat_alloc_output_context2(&context_, nullptr, nullptr, name_.c_str()),
              name_ +
                  ": no container for this name (use .mp4, .mkv or .mov, or name one with "
                  "--output-format: mpegts, flv, nut, matroska, v4l2)");
  }
  // The muxer reopens its url for the faststart pass: it must be the file being written.
  av_freep(&context_->url);
  context_->url = av_strdup(path_.c_str());
}

OutputContainer::~OutputContainer() {
  if (!context_) return;
  if (context_->pb && !(context_->oformat->flags & AVFMT_NOFILE)) avio_closep(&context_->pb);
  avformat_free_context(context_);
}

bool OutputContainer::is_mp4() const {
  const std::string muxer = context_->oformat->name;
  return muxer.find("mp4") != std::string::npos || muxer == "mov";
}

void OutputContainer::WriteHeader(bool faststart, const ContainerTags& tags) {
  if (!(context_->oformat->flags & AVFMT_NOFILE))
    av::Check(avio_open(&context_->pb, path_.c_str(), AVIO_FLAG_WRITE), "opening " + name_);
  if (live_) {
    context_->flags |= AVFMT_FLAG_FLUSH_PACKETS;
    context_->max_interleave_delta = 1;  // never hold a packet back for another stream's
  }
  for (const auto& [key, value] : tags)
    av_dict_set(&context_->metadata, key.c_str(), value.c_str(), 0);
  AVDictionary* options = nullptr;
  std::string movflags;
  if (is_mp4() && faststart && !live_) movflags += "+faststart";
  if (is_mp4() && !tags.empty()) movflags += "+use_metadata_tags";  // keys of our own
  if (!movflags.empty()) av_dict_set(&options, "movflags", movflags.c_str(), 0);
  // The edit list that carries a first frame's time is in the movie's time scale (1/1000 by
  // default): the video's own keeps a start mid-clip exact (a segment's, an offset input's).
  for (unsigned i = 0; is_mp4() && i < context_->nb_streams; ++i)
    if (context_->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO &&
        context_->streams[i]->time_base.den > 0) {
      av_dict_set_int(&options, "movie_timescale", context_->streams[i]->time_base.den, 0);
      break;
    }
  const int rc = avformat_write_header(context_, &options);
  av_dict_free(&options);
  av::Check(rc, "writing the header of " + name_);
}

void OutputContainer::Finish() {
  av::Check(av_write_trailer(context_), name_ + ": finishing the file");
  if (context_->pb && !(context_->oformat->flags & AVFMT_NOFILE)) {
    if (context_->pb->error < 0) av::Check(context_->pb->error, name_ + ": writing");
    av::Check(avio_closep(&context_->pb), name_ + ": closing");
  }
}

void OutputContainer::Write(AVPacket* packet, const std::string& what) {
  av::Check(live_ ? av_write_frame(context_, packet) : av_interleaved_write_frame(context_, packet),
            name_ + ": writing " + what);
  if (live_ && context_->pb) avio_flush(context_->pb);
}

std::string ContainerTag(const AVFormatContext* input, const std::string& key) {
  const AVDictionaryEntry* entry = av_dict_get(input->metadata, key.c_str(), nullptr, 0);
  return entry ? entry->value : "";
}

}  // namespace retarget
