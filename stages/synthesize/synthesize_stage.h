// The synthesize stage: the subject's face drawn at the fitted points and orientation. A
// frame whose face would show (almost) nothing, nearly every triangle turned away, shows the
// last good one instead: held, as for a fit that failed.
#pragma once

#include <cstdint>

#include "pipeline/options.h"
#include "pipeline/stage.h"
#include "stages/synthesize/face_synthesizer.h"

namespace retarget {

// The configuration's section for SynthesizeOptions (config/default.yaml).
const OptionTable<SynthesizeOptions>& TableOf(const SynthesizeOptions&);

class SynthesizeStage : public FrameStage {
 public:
  explicit SynthesizeStage(const FaceSynthesizer& synthesizer) : synthesizer_(synthesizer) {}
  std::string_view name() const override { return "synthesize"; }
  bool reads_whole_image() const override { return false; }  // no pixels
  Contract contract() const override {
    return {{SlotOf<FitResult>(), SlotOf<Orientation>()}, {SlotOf<SynthesizedFace>()}};
  }
  void process(Frame& frame, StageContext& ctx) override;
  StageSummary close(StageContext& ctx) override;

 private:
  const FaceSynthesizer& synthesizer_;
  bool have_last_ = false;
  SynthesizedFace last_;  // the last frame's face that was not a failure
  int64_t held_ = 0;
  std::string held_reason_;
};

}  // namespace retarget
