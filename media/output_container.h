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
  // The format from `name_for_format`'s extension, to be written to `path` (RunError when
  // the name has no container).
  OutputContainer(const std::string& path, const std::string& name_for_format);
  ~OutputContainer();
  OutputContainer(const OutputContainer&) = delete;
  OutputContainer& operator=(const OutputContainer&) = delete;

  AVFormatContext* get() const { return context_; }
  const std::string& name() const { return name_; }
  bool is_mp4() const;  // MP4 or MOV

  // Opens the file and writes the header (after the streams were added).
  void WriteHeader(bool faststart, const ContainerTags& tags = {});
  // Writes the trailer and closes the file, checking each step (a full disk shows here).
  void Finish();

 private:
  std::string path_, name_;
  AVFormatContext* context_ = nullptr;
};

// The tag `key` of a file's container (empty when absent).
std::string ContainerTag(const AVFormatContext* input, const std::string& key);

}  // namespace retarget
