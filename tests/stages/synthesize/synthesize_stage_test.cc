// The synthesize stage on frames: a face turned away from the camera is not drawn as nothing,
// the last good face is held.
#include <catch2/catch.hpp>

#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/synthesize_stage.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

TEST_CASE("A frame whose face would be turned away holds the last good face",
          "[synthesize][stage]") {
  const TwoPoseSubject subject;
  const Rig& rig = subject.rig;
  const RigModel& model = subject.model;
  const FaceSynthesizer& synthesizer = *subject.synthesizer;
  SynthesizeStage stage(synthesizer);
  StageContext ctx;
  const std::vector<double>& neutral = subject.neutral;
  const Points good = synthesizer.PointsAt({0, 0, 0}, neutral, 0.8, {80, 84});
  Points mirrored = good;  // every triangle goes round the other way
  for (auto& p : mirrored) p.x = 160 - p.x;
  auto frame_of = [&](const Points& points) {
    Frame frame;
    frame.image = cv::Mat(160, 160, CV_8UC3, cv::Scalar::all(128));
    frame.status = FrameStatus::kOk;  // as the fit stage leaves a fitted frame
    FitResult fit;
    fit.ok = true;
    fit.points = points;
    fit.weights = neutral;
    fit.point_weights = UniformShape(points, neutral).mix;
    frame.Put(std::move(fit));
    frame.Put(OrientHead(rig, model, good, neutral));
    return frame;
  };
  Frame first = frame_of(good);
  stage.process(first, ctx);
  const SynthesizedFace& drawn = first.Get<SynthesizedFace>();
  REQUIRE(NothingDrawn(drawn).empty());
  CHECK(first.status == FrameStatus::kOk);

  Frame turned = frame_of(mirrored);
  stage.process(turned, ctx);
  const SynthesizedFace& held = turned.Get<SynthesizedFace>();
  CHECK(turned.status == FrameStatus::kHeld);
  CHECK(held.roi == drawn.roi);
  CHECK(held.drawn == drawn.drawn);
  const StageSummary summary = stage.close(ctx);
  REQUIRE(summary.warnings.size() == 1);
  CHECK(summary.warnings[0].find("1 frame showed almost nothing") != std::string::npos);
}

}  // namespace retarget
