// The composite stage on frames: the face drawn into the frame and marked as changed for
// the encoder, nothing drawn on a frame passed through, and the face fading back in after it.
#include <catch2/catch.hpp>

#include "media/decoded_picture.h"
#include "stages/composite/composite_stage.h"
#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

TEST_CASE("The composite stage draws the face, marks it changed and fades it back in",
          "[composite][stage]") {
  const TwoPoseSubject s;
  const Points points = s.synthesizer->PointsAt({0, 0, 0}, s.neutral, 0.8, {80, 84});
  const SynthesizedFace face = s.synthesizer->Render(UniformShape(points, s.neutral), {160, 160},
                                                     OrientHead(s.rig, s.model, points, s.neutral));
  REQUIRE(NothingDrawn(face).empty());
  CompositeOptions options;
  options.fade_frames = 4;
  CompositeStage stage(options, LayoutOf(s.rig));
  StageContext ctx;
  auto frame_of = [&](FrameStatus status) {
    Frame frame;
    frame.image = cv::Mat(160, 160, CV_8UC3, cv::Scalar(90, 120, 170));
    frame.status = status;
    frame.Put(DecodedPicture{});
    frame.Put(TrackResult{});
    frame.Put(face);
    return frame;
  };
  auto peak_alpha = [](const Frame& frame) {
    double peak = 0;
    const cv::Mat& alpha = frame.Get<CompositeResult>().alpha;
    if (!alpha.empty()) cv::minMaxLoc(alpha, nullptr, &peak);
    return peak;
  };

  // Drawn at full opacity from the start (nothing was lost before), and marked for the encoder.
  Frame first = frame_of(FrameStatus::kOk);
  const cv::Mat before = first.image.clone();
  stage.process(first, ctx);
  const cv::Rect drawn = first.Get<CompositeResult>().roi;
  CHECK(!drawn.empty());
  CHECK(first.Get<DecodedPicture>().changed == drawn);
  CHECK(cv::norm(first.image, before, cv::NORM_INF) > 0);
  CHECK(peak_alpha(first) == Approx(1.0));

  Frame passed = frame_of(FrameStatus::kPassthrough);
  const cv::Mat untouched = passed.image.clone();
  stage.process(passed, ctx);
  CHECK(passed.Get<CompositeResult>().roi.empty());
  CHECK(passed.Get<DecodedPicture>().changed.empty());
  CHECK(cv::norm(passed.image, untouched, cv::NORM_INF) == 0);

  // Back in over fade_frames: a quarter, a half, ..., then whole.
  for (int k = 1; k <= 5; ++k) {
    Frame again = frame_of(FrameStatus::kOk);
    stage.process(again, ctx);
    INFO("frame " << k << " after the gap");
    CHECK(peak_alpha(again) == Approx(std::min(1.0, k / 4.0)).margin(0.01));
  }
}

}  // namespace retarget
