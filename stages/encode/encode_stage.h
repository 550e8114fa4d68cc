// The encode stage: VideoWriter behind the FrameStage interface. It writes a SafeOutput's
// temporary file, created in open() (so after the input has been opened and checked) and
// renamed into place by commit() once the whole run has succeeded; a run that fails or is
// destroyed uncommitted leaves nothing behind.
#pragma once

#include <memory>
#include <string>

#include "base/safe_output.h"
#include "media/picture_colour.h"
#include "media/video_writer.h"
#include "pipeline/options.h"
#include "pipeline/stage.h"

namespace retarget {

struct EncodeOptions : VideoWriterOptions {};
// The configuration's section for EncodeOptions.
const OptionTable<EncodeOptions>& TableOf(const EncodeOptions&);

class EncodeStage : public FrameStage {
 public:
  // Writes `final_path` (container chosen by its extension) through a temporary file.
  EncodeStage(std::string final_path, bool overwrite, EncodeOptions options)
      : final_path_(std::move(final_path)), overwrite_(overwrite), options_(options) {}
  std::string_view name() const override { return "encode"; }
  bool reads_whole_image() const override { return false; }  // asks for VideoWriter::Reads
  bool sees_warm_up() const override { return false; }       // an output
  Contract contract() const override { return {{ImageSlot()}, {}}; }
  void open(const StreamInfo& stream, StageContext& ctx) override;
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;
  void commit() override;

 private:
  std::string final_path_;
  bool overwrite_;
  std::unique_ptr<SafeOutput> output_;
  EncodeOptions options_;
  std::unique_ptr<VideoWriter> writer_;
  PictureColour colour_;
  std::vector<std::string> warnings_;
};

}  // namespace retarget
