// The track stage on frames with an imported track: each frame's points as the track gives
// them, frames it skips or puts outside the picture without a face, and what it counts.
#include <catch2/catch.hpp>

#include "pipeline/logging.h"
#include "stages/track/track_stage.h"

namespace retarget {

TEST_CASE("The track stage hands on an imported track frame by frame", "[track][stage]") {
  const Points face{{40, 40}, {60, 40}, {50, 55}, {42, 66}, {58, 66}};
  Points outside = face;
  for (auto& p : outside) p.x += 500;  // a damaged track: beyond a 100 px picture
  std::vector<TrackedFace> faces = {{0, face, 0.9, std::nullopt, {}},
                                    {2, face, 0.8, std::nullopt, {}},
                                    {3, outside, 0.8, std::nullopt, {}}};
  TrackStage stage({}, static_cast<int>(face.size()), TrackInMemory(std::move(faces)));
  CHECK(stage.contract().provides == std::set<SlotId>{SlotOf<TrackResult>()});
  StageContext ctx;
  ctx.log = StageLogger("track");
  stage.open({}, ctx);
  std::vector<TrackResult> got;
  for (int64_t i = 0; i < 4; ++i) {
    Frame frame;
    frame.index = i;
    frame.image = cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0));
    stage.process(frame, ctx);
    got.push_back(frame.Get<TrackResult>());
  }
  CHECK(got[0].found);
  CHECK(got[0].points == face);
  CHECK(got[0].confidence == Approx(0.9));
  CHECK(!got[1].found);  // not in the track
  CHECK(got[2].found);
  CHECK(!got[3].found);  // outside the picture
  const StageSummary summary = stage.close(ctx);
  CHECK(summary.counts[0] == std::pair<std::string, int64_t>{"faces found", 2});
  CHECK(summary.counts[1] == std::pair<std::string, int64_t>{"frames without a face", 2});
  // Said once each at the end: the damaged frame, and a face this small (20 px).
  REQUIRE(summary.warnings.size() == 2);
  CHECK(summary.warnings[0].find("outside the picture in 1 frame") != std::string::npos);
  CHECK(summary.warnings[1].find("too small to carry the subject's detail") != std::string::npos);
  // A whole-clip pass also provides the faces it follows back.
  const TrackStage pass({}, 5, TrackInMemory({}), {}, Backfill::kFollowBack);
  CHECK(pass.contract().provides.count(SlotOf<FollowedBack>()) == 1);
}

}  // namespace retarget
