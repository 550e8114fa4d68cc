// A container file being muxed: the format named by a file name's extension, written into
// another path (a SafeOutput's temporary file), with the header's options (faststart, tags)
// and the trailer's checks in one place for every writer.
#pragma once

#include <map>
#include <string>

#include "media/av_util.h"

namespace retarget {

// Container-level metadata, e.g. {"retarget_segment": "{...}"}; MP4 keeps any key.
using ContainerTags = std::map<std::string, std::string>;

class OutputContainer {
 public:
  // The format named (FFmpeg's muxer: mpegts, nut, flv, v4l2), or else the one of
  // `name_for_format`'s extension, to be written to `path` (a file or a URL FFmpeg writes;
  // RunError when neither names a container).
  OutputContainer(const std::string& path, const std::string& name_for_format,
                  const std::string& format = "");
  ~OutputContainer();
  OutputContainer(const OutputContainer&) = delete;
  OutputContainer& operator=(const OutputContainer&) = delete;

  AVFormatContext* get() const { return context_; }
  const std::string& name() const { return name_; }
  bool is_mp4() const;  // MP4 or MOV
  // Live: each packet goes out as it comes (no interleaving buffer, the I/O flushed).
  void SetLive() { live_ = true; }
  bool live() const { return live_; }
  // Writes a packet: interleaved by time in a file, as it comes when live.
  void Write(AVPacket* packet, const std::string& what);

  // Opens the file and writes the header (after the streams were added).
  void WriteHeader(bool faststart, const ContainerTags& tags = {});
  // Writes the trailer and closes the file, checking each step (a full disk shows here).
  void Finish();

 private:
  std::string path_, name_;
  AVFormatContext* context_ = nullptr;
  bool live_ = false;
};

// The tag `key` of a file's container (empty when absent).
std::string ContainerTag(const AVFormatContext* input, const std::string& key);

}  // namespace retarget
