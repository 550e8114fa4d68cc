// The composite stage: the synthesized face into the frame; after a stretch without a face
// it fades back in over fade_frames instead of popping.
#pragma once

#include <vector>

#include "pipeline/stage.h"
#include "stages/composite/compositor.h"

namespace retarget {

class CompositeStage : public FrameStage {
 public:
  CompositeStage(CompositeOptions options, std::vector<int> outline)
      : options_(options), outline_(std::move(outline)) {}
  std::string_view name() const override { return "composite"; }
  Contract contract() const override {
    return {{ImageSlot(), SlotOf<FitResult>(), SlotOf<SynthesizedFace>()},
            {SlotOf<CompositeResult>()}};
  }
  void process(Frame& frame, StageContext& ctx) override;

 private:
  CompositeOptions options_;
  std::vector<int> outline_;
  int since_lost_ = 1 << 20;
};

}  // namespace retarget
