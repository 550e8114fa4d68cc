// --debug-video: side by side, per frame, the reference with the tracked points, the
// synthesized face with its mesh (triangles turned away in red), the blending sources (the
// face tinted by them, with their weights) and the composite; a frame counter, the angles
// and the status on each. Two thin stages: one keeps the reference before compositing, one
// draws and encodes (H.264, no sound) into a safe output committed when the run succeeds.
#pragma once

#include <memory>
#include <string>

#include "base/safe_output.h"
#include "media/video_writer.h"
#include "pipeline/stage.h"
#include "stages/rig/rig.h"

namespace retarget {

// The reference frame before compositing.
struct OriginalImage {
  static constexpr const char* kSlot = "original";
  cv::Mat image;
};

class KeepOriginalStage : public FrameStage {
 public:
  std::string_view name() const override { return "keep"; }
  bool sees_warm_up() const override { return false; }  // for an output only
  Contract contract() const override { return {{ImageSlot()}, {SlotOf<OriginalImage>()}}; }
  void process(Frame& frame, StageContext&) override {
    frame.Put(OriginalImage{frame.image.clone()});
  }
};

class DebugVideoStage : public FrameStage {
 public:
  DebugVideoStage(std::string path, bool overwrite, const Rig& rig)
      : path_(std::move(path)), overwrite_(overwrite), rig_(rig) {}
  std::string_view name() const override { return "debug"; }
  bool sees_warm_up() const override { return false; }  // an output
  Contract contract() const override;
  void open(const StreamInfo& stream, StageContext& ctx) override;
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;
  void commit() override;

  // The mosaic for one frame (the size of the frame).
  cv::Mat Draw(const Frame& frame) const;

 private:
  std::string path_;
  bool overwrite_;
  const Rig& rig_;
  std::unique_ptr<SafeOutput> output_;
  std::unique_ptr<VideoWriter> writer_;
};

}  // namespace retarget
