// The orient stage on frames: each fitted face's orientation, and the frames turned further
// than the rig's photos flagged and warned of.
#include <catch2/catch.hpp>

#include "stages/orient/orient_stage.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

TEST_CASE("The orient stage orients each fitted face and flags those beyond the rig",
          "[orient][stage]") {
  const TwoPoseSubject s;
  double rig_max = -90;
  for (const auto& a : s.model.angles) rig_max = std::max(rig_max, a.yaw_deg);
  OrientStage stage(s.rig, s.model);
  StageContext ctx;
  auto frame_at = [&](double yaw) {
    Frame frame;
    frame.status = FrameStatus::kOk;
    FitResult fit;
    fit.ok = true;
    fit.points = s.synthesizer->PointsAt({yaw, 0, 0}, s.neutral, 0.8, {160, 160});
    fit.weights = s.neutral;
    frame.Put(std::move(fit));
    stage.process(frame, ctx);
    return frame.Get<Orientation>();
  };
  constexpr double kYawToleranceDeg = 3;
  const Orientation within = frame_at(rig_max - 5);
  REQUIRE(within.ok);
  CHECK(within.angles.yaw_deg == Approx(rig_max - 5).margin(kYawToleranceDeg));
  CHECK(!within.beyond_rig);
  const Orientation beyond = frame_at(rig_max + 25);
  REQUIRE(beyond.ok);
  CHECK(beyond.beyond_rig);
  const StageSummary summary = stage.close(ctx);
  REQUIRE(summary.warnings.size() == 1);
  CHECK(summary.warnings[0].find("1 frames turn further than the rig's photos") !=
        std::string::npos);
}

}  // namespace retarget
