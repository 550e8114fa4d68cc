// The synthesize stage: the subject's face drawn at the fitted points and orientation.
#pragma once

#include "pipeline/stage.h"
#include "stages/synthesize/face_synthesizer.h"

namespace retarget {

class SynthesizeStage : public FrameStage {
 public:
  explicit SynthesizeStage(const FaceSynthesizer& synthesizer) : synthesizer_(synthesizer) {}
  std::string_view name() const override { return "synthesize"; }
  Contract contract() const override {
    return {{SlotOf<FitResult>(), SlotOf<Orientation>()}, {SlotOf<SynthesizedFace>()}};
  }
  void process(Frame& frame, StageContext& ctx) override;

 private:
  const FaceSynthesizer& synthesizer_;
};

}  // namespace retarget
