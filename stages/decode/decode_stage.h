// The decode source: VideoReader behind the FrameSource interface.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "media/decoded_picture.h"
#include "media/video_reader.h"
#include "pipeline/options.h"
#include "pipeline/stage.h"

namespace retarget {

struct DecodeOptions : VideoReaderOptions {
  // Frames handed out no faster than their timestamps say (--live on a file: as a camera
  // would deliver them).
  bool paced = false;
};
// The configuration's section for DecodeOptions.
const OptionTable<DecodeOptions>& TableOf(const DecodeOptions&);

class DecodeSource : public FrameSource {
 public:
  DecodeSource(std::string path, DecodeOptions options)
      : path_(std::move(path)), options_(options) {}
  std::string_view name() const override { return "decode"; }
  Contract contract() const override { return {{}, {ImageSlot(), SlotOf<DecodedPicture>()}}; }
  StreamInfo open(StageContext& ctx) override;
  bool next(Frame& frame, StageContext& ctx) override;
  std::optional<std::chrono::steady_clock::time_point> due(const Frame& frame) override;
  int64_t restrict(const FrameRange& range) override;
  StageSummary close(StageContext& ctx) override;

 private:
  std::string path_;
  DecodeOptions options_;
  FrameRange range_;
  int64_t skip_until_ = 0;  // the reader's first frames dropped (a seek that failed)
  int64_t read_ = 0;        // frames read from the reader
  std::unique_ptr<VideoReader> reader_;
  // Paced: the first frame's pts and when it was handed out.
  int64_t paced_from_pts_ = INT64_MIN;
  std::chrono::steady_clock::time_point paced_from_;
};

}  // namespace retarget
