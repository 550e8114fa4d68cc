// The decode source and the encode stage as a run of their own: the source hands on each
// frame's decoded picture, and the encoder's file appears only when the run is committed.
#include <catch2/catch.hpp>

#include "media/decoded_picture.h"
#include "pipeline/runner.h"
#include "stages/decode/decode_stage.h"
#include "stages/encode/encode_stage.h"
#include "tests/testing/helpers.h"
#include "tests/testing/moving_face.h"

namespace retarget {
using namespace testing;

namespace {

// Checks that every frame arrives with its decoded picture and nothing drawn.
class ExpectPicture : public FrameStage {
 public:
  std::string_view name() const override { return "expect"; }
  Contract contract() const override { return {{SlotOf<DecodedPicture>()}, {}}; }
  void process(Frame& frame, StageContext&) override {
    const DecodedPicture& decoded = frame.Get<DecodedPicture>();
    pictures += decoded.picture != nullptr && decoded.changed.empty();
  }
  int pictures = 0;
};

}  // namespace

TEST_CASE("The decode source hands on the decoded picture; the encoder commits its file",
          "[decode][encode][stage]") {
  TempDir dir;
  const std::string clip = dir / "in.mp4", out = dir / "out.mkv";
  WriteMovingFaceClip(clip, SmallFaceClip({160, 120}, 60), 12, false);
  EncodeOptions encode;
  encode.codec = VideoCodec::kFfv1;
  std::vector<std::unique_ptr<FrameStage>> stages;
  auto expect = std::make_unique<ExpectPicture>();
  ExpectPicture* seen = expect.get();
  stages.push_back(std::move(expect));
  stages.push_back(std::make_unique<EncodeStage>(out, false, encode));
  Runner runner(std::make_unique<DecodeSource>(clip, DecodeOptions{}), std::move(stages));
  std::atomic<bool> cancel{false};
  const RunSummary summary = runner.Run(cancel);
  CHECK(summary.frames == 12);
  CHECK(seen->pictures == 12);
  CHECK(!fs::exists(out));  // written to a temporary until the run is committed
  runner.Commit();
  REQUIRE(fs::exists(out));
  CHECK(Probe(out).frame_times.size() == 12);
}

}  // namespace retarget
