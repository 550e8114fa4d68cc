#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "app/report.h"
#include "face/face_results.h"

namespace retarget {

TEST_CASE("A report line is JSON whatever the rig's names hold", "[report]") {
  Rig rig;
  rig.scheme = PointScheme::kCustom;
  rig.n_points = 3;
  rig.expressions = {"sm\"ile", "back\\slash", "new\nline"};
  rig.photos.resize(1);
  rig.photos[0].file = "caf\xC3\xA9 \"1\".png";
  Frame frame;
  frame.index = 7, frame.pts = 14, frame.status = FrameStatus::kOk;
  frame.stage_ms = {{"decode", 1.234}, {"fit", 0.5}};
  FitResult& fit = frame.Put(FitResult{});
  fit.ok = true;
  fit.points = {{1.005, 2}, {3, 4}, {5, 6}};
  fit.weights = {0.25, 0.5, 0.25};
  fit.motion_px = std::nan("");
  frame.Put(SynthesizedFace{}).sources = {{0, 1.0}};
  StreamInfo stream;
  stream.time_base = {1, 2};
  const Json neutral = {{"frame", 3}};

  const std::string line = FormatReportLine(frame, stream, rig, LayoutOf(rig), neutral);
  INFO(line);
  const auto parsed = nlohmann::json::parse(line);  // throws if it is not JSON
  CHECK(parsed["frame"] == 7);
  CHECK(parsed["time_s"] == 7.0);
  CHECK(parsed["status"] == "ok");
  CHECK(parsed["expression"]["sm\"ile"] == 0.25);
  CHECK(parsed["expression"]["new\nline"] == 0.25);
  CHECK(parsed["motion_px"].is_null());  // not finite: null, not nan
  CHECK(parsed["sources"]["caf\xC3\xA9 \"1\".png"] == 1.0);
  CHECK(parsed["stage_ms"]["decode"] == 1.23);
  CHECK(parsed["neutral"]["frame"] == 3);
  // Spaced as documented (docs/report.md), keys in their documented order.
  CHECK(line.rfind("{\"frame\": 7, \"pts\": 14, \"time_s\": 7.0, \"status\": \"ok\"", 0) == 0);
}

}  // namespace retarget
