#include "stages/encode/encode_stage.h"

#include "base/error.h"
#include "media/decoded_picture.h"
#include "media/media_url.h"

namespace retarget {

const OptionTable<EncodeOptions>& TableOf(const EncodeOptions&) {
  static const auto table =
      OptionTable<EncodeOptions>("encode")
          .Choice("codec", &EncodeOptions::codec,
                  {{"libx264", VideoCodec::kH264}, {"ffv1", VideoCodec::kFfv1}},
                  "video encoder: H.264 that plays everywhere, or lossless FFV1 (.mkv)")
          .Int("crf", &EncodeOptions::crf, 0, 51,
               "x264 constant rate factor: lower is better and larger, 0 = lossless")
          .Choice("preset", &EncodeOptions::preset,
                  {{"ultrafast", "ultrafast"},
                   {"superfast", "superfast"},
                   {"veryfast", "veryfast"},
                   {"faster", "faster"},
                   {"fast", "fast"},
                   {"medium", "medium"},
                   {"slow", "slow"},
                   {"slower", "slower"},
                   {"veryslow", "veryslow"}},
                  "x264 speed/size trade-off")
          .Int("threads", &EncodeOptions::threads, 0, 64, "encoder threads, 0 = automatic")
          .Choice(
              "audio", &EncodeOptions::audio,
              {{"copy", AudioMode::kCopy}, {"aac", AudioMode::kAac}, {"none", AudioMode::kNone}},
              "audio streams: copied (AAC where the container needs it), all AAC, or none")
          .Int("audio_bitrate_kbps", &EncodeOptions::audio_bitrate_kbps, 32, 512,
               "AAC bit rate when audio is re-encoded")
          .Bool("faststart", &EncodeOptions::faststart,
                "MP4/MOV: put the index first so the file plays while it loads");
  return table;
}

void EncodeStage::open(const StreamInfo& stream, StageContext& ctx) {
  auto log = ctx.log;
  // A file is written beside its place and put there at the end; a stream, a pipe or a
  // device as it goes.
  const bool file = IsLocalOutput(final_path_, options_.format);
  if (file) output_ = std::make_unique<SafeOutput>(final_path_, overwrite_);
  writer_ = std::make_unique<VideoWriter>(
      file ? output_->temp_path() : FfmpegOutputUrl(final_path_), final_path_, stream, options_,
      [this, log](const std::string& w) {
        log->warn("{}", w);
        warnings_.push_back(w);
      });
  ctx.log->info("{}: {}", final_path_, writer_->Describe());
}

void EncodeStage::process(Frame& frame, StageContext&) {
  const DecodedPicture* decoded = frame.Find<DecodedPicture>();
  if (decoded)  // colours converted on demand: what the encoder converts back
    ColourIn(frame, writer_->Reads(decoded->picture.get(), decoded->changed), colour_);
  writer_->Write(frame.image, frame.pts, frame.duration, decoded ? decoded->picture.get() : nullptr,
                 decoded ? decoded->changed : cv::Rect());
}

void EncodeStage::commit() {
  if (!writer_) throw RunError(final_path_ + ": nothing was written");
  if (output_) output_->Commit();
}

StageSummary EncodeStage::close(StageContext&) {
  writer_->Finish();
  StageSummary summary;
  summary.counts = {{"frames", writer_->frames()}};
  summary.warnings = warnings_;
  return summary;
}

}  // namespace retarget
