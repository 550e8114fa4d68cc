// The fit stage on frames: found faces are fitted, and a frame without one follows
// track.on_lost (docs/bad-input.md row 9): held, passed through, or the run fails.
#include <catch2/catch.hpp>

#include "stages/fit/fit_stage.h"
#include "stages/rig/rig_model.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

struct FitFixture : TwoPoseSubject {
  // A frame whose tracker found the rig's first photo's face, or nothing.
  Frame FrameWith(int64_t index, bool found) const {
    Frame frame;
    frame.index = index;
    TrackResult track;
    track.found = found;
    if (found) track.points = rig.photos[0].points;
    frame.Put(std::move(track));
    return frame;
  }
};

FitOptions Absolute() {
  FitOptions options;
  options.mode = FitMode::kAbsolute;  // the rig's own face fits exactly
  return options;
}

}  // namespace

TEST_CASE("The fit stage fits found faces and treats a lost one by track.on_lost", "[fit][stage]") {
  const FitFixture f;
  StageContext ctx;
  constexpr double kFittedPx = 0.5;  // the rig's own photo, fitted by its own model
  for (const LostPolicy policy : {LostPolicy::kHold, LostPolicy::kPassthrough}) {
    INFO("policy " << int(policy));
    FitStage stage(f.rig, f.model, Absolute(), policy, {}, nullptr);
    Frame before = f.FrameWith(0, false);  // lost before any fit: nothing to hold
    stage.process(before, ctx);
    CHECK(before.status == FrameStatus::kPassthrough);
    CHECK(!before.Get<FitResult>().ok);

    Frame fitted = f.FrameWith(1, true);
    stage.process(fitted, ctx);
    const FitResult& fit = fitted.Get<FitResult>();
    REQUIRE(fit.ok);
    CHECK(fitted.status == FrameStatus::kOk);
    CHECK(MaxError(fit.points, f.rig.photos[0].points) < kFittedPx);

    Frame lost = f.FrameWith(2, false);
    stage.process(lost, ctx);
    if (policy == LostPolicy::kHold) {
      CHECK(lost.status == FrameStatus::kHeld);
      CHECK(MaxError(lost.Get<FitResult>().points, fit.points) == 0);
    } else {
      CHECK(lost.status == FrameStatus::kPassthrough);
      CHECK(!lost.Get<FitResult>().ok);
    }
    const StageSummary summary = stage.close(ctx);
    REQUIRE(!summary.counts.empty());
    CHECK(summary.counts[0] ==
          std::pair<std::string, int64_t>{"held", policy == LostPolicy::kHold ? 1 : 0});
  }
  FitStage failing(f.rig, f.model, Absolute(), LostPolicy::kFail, {}, nullptr);
  Frame lost = f.FrameWith(7, false);
  CHECK_THROWS_WITH(failing.process(lost, ctx),
                    Catch::Contains("no face in frame 7 (track.on_lost: fail)"));
}

}  // namespace retarget
