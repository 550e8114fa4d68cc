// The composite stage: the synthesized face into the frame, its tone following the
// performer's smoothly from frame to frame; after a stretch without a face it fades back in
// over fade_frames instead of popping.
#pragma once

#include <vector>

#include "media/picture_colour.h"
#include "pipeline/options.h"
#include "pipeline/stage.h"
#include "stages/composite/compositor.h"

namespace retarget {

// The configuration's section for CompositeOptions (config/default.yaml).
const OptionTable<CompositeOptions>& TableOf(const CompositeOptions&);

class CompositeStage : public FrameStage {
 public:
  CompositeStage(CompositeOptions options, FaceLayout layout)
      : options_(options), layout_(std::move(layout)) {}
  std::string_view name() const override { return "composite"; }
  bool reads_whole_image() const override { return false; }  // asks for CompositeReads
  Contract contract() const override {
    return {{ImageSlot(), SlotOf<TrackResult>(), SlotOf<SynthesizedFace>()},
            {SlotOf<CompositeResult>()}};
  }
  void process(Frame& frame, StageContext& ctx) override;

 private:
  CompositeOptions options_;
  FaceLayout layout_;
  CompositeState state_;
  PictureColour colour_;  // the frame's colours where it reads them, when converted on demand
  int since_lost_ = 1 << 20;
};

}  // namespace retarget
