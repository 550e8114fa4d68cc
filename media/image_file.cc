#include "media/image_file.h"

#include <cstdlib>
#include <string_view>

#include "base/error.h"
#include "media/video_reader.h"

namespace retarget {
namespace {

// FFmpeg's demuxers for still images: image2 (by extension) and the *_pipe ones (by
// content). Anything else (a video, a text file FFmpeg would show as a terminal
// recording) is not a photo.
bool IsImageDemuxer(std::string_view name) {
  return name == "image2" || (name.size() > 5 && name.substr(name.size() - 5) == "_pipe");
}

// The EXIF orientation (1-8) applied to the pixels, as imread does.
cv::Mat Upright(cv::Mat image, int orientation) {
  if (orientation >= 5 && orientation <= 8) cv::transpose(image, image);
  switch (orientation) {
    case 2:  // mirrored
    case 6:  // turned 90 degrees clockwise
      cv::flip(image, image, 1);
      break;
    case 3:  // upside down
    case 7:
      cv::flip(image, image, -1);
      break;
    case 4:
    case 8:  // turned 90 degrees counter-clockwise
      cv::flip(image, image, 0);
      break;
    default:
      break;
  }
  return image;
}

}  // namespace

cv::Mat ReadImageFile(const std::string& path) {
  try {
    VideoReaderOptions options;
    options.threads = 1;
    options.max_megapixels = double(1 << 30) / 1e6;
    options.strict = true;  // a damaged photo is not read half
    options.keep_source = true;
    VideoReader reader(path, options);
    if (!IsImageDemuxer(reader.info().container)) return {};
    DecodedFrame frame;
    if (!reader.Read(&frame)) return {};
    int orientation = 1;
    if (frame.source) {
      if (const AVDictionaryEntry* e =
              av_dict_get(frame.source->metadata, "Orientation", nullptr, 0))
        orientation = std::atoi(e->value);
    }
    return Upright(frame.bgr, orientation);
  } catch (const RunError&) {
    return {};
  }
}

}  // namespace retarget
