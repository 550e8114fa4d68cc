#include <catch2/catch.hpp>

#include <fstream>

#include "base/error.h"
#include "stages/track/track_io.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using testing::TempDir;

TEST_CASE("JSON lines round-trip, with unknown points and frames without a face", "[track][io]") {
  TempDir dir;
  TrackedFace a{0, {{1.5, 2.25}, {NAN, NAN}, {3, 4}, {5, 6}}, 0.8, HeadAngles{10, -5, 2}};
  TrackedFace b{3, {{7, 8}, {9, 10}, {11, 12}, {13, 14}}, 1.0, std::nullopt};
  {
    std::ofstream out(dir / "t.jsonl");
    out << FormatTrackLine(a) << "\n\n" << FormatTrackLine(b) << "\n";
  }
  auto reader = OpenTrack(dir / "t.jsonl");
  const auto f0 = reader->ForFrame(0);
  REQUIRE(f0);
  CHECK(f0->points[0] == cv::Point2d(1.5, 2.25));
  CHECK_FALSE(IsKnown(f0->points[1]));
  CHECK(f0->confidence == Approx(0.8));
  REQUIRE(f0->angles);
  CHECK(f0->angles->yaw_deg == Approx(10));
  CHECK_FALSE(reader->ForFrame(1));
  CHECK_FALSE(reader->ForFrame(2));
  const auto f3 = reader->ForFrame(3);
  REQUIRE(f3);
  CHECK_FALSE(f3->angles);
  CHECK_FALSE(reader->ForFrame(4));
  CHECK(reader->points() == 4);
  // null is unknown too
  CHECK_FALSE(IsKnown(ParseTrackLine(R"({"frame": 1, "points": [null, [1, 2]]})", "x").points[0]));
}

TEST_CASE("Malformed track lines are refused naming the file and line", "[track][io]") {
  auto error = [](const std::string& text) {
    TempDir dir;
    std::ofstream(dir / "t.jsonl") << text;
    try {
      auto r = OpenTrack(dir / "t.jsonl");
      for (int f = 0; f < 10; ++f) r->ForFrame(f);
    } catch (const RunError& e) {
      const std::string what = e.what();
      return what.substr(what.find("t.jsonl") + 9);
    }
    return std::string();
  };
  CHECK(error("{\"frame\": 0, \"points\": [[1, 2]]\n").rfind("line 1: not JSON", 0) == 0);
  CHECK(error("{\"points\": [[1, 2]]}\n") == "line 1: no \"frame\"");
  CHECK(error("{\"frame\": -1, \"points\": [[1, 2]]}\n") ==
        "line 1: \"frame\" must be a whole number from 0");
  CHECK(error("{\"frame\": 0, \"points\": [[1]]}\n") ==
        "line 1: each point must be [x, y] (or null, or [-1, -1] when unknown)");
  CHECK(error("{\"frame\": 0, \"points\": [[1, \"a\"]]}\n") ==
        "line 1: \"points\" must be a number");
  CHECK(error("{\"frame\": 2, \"points\": [[1, 2]]}\n{\"frame\": 1, \"points\": [[1, 2]]}\n") ==
        "line 2: frame 1 after frame 2: frames must increase");
  CHECK(
      error(
          "{\"frame\": 0, \"points\": [[1, 2]]}\n{\"frame\": 1, \"points\": [[1, 2], [3, 4]]}\n") ==
      "line 2: 2 points where earlier lines have 1");
  CHECK(error("[1, 2]\n") == "line 1: expected an object {\"frame\": ..., \"points\": ...}");
}

TEST_CASE("Each point's confidence and the hidden points round-trip, and are checked",
          "[track][io]") {
  TrackedFace face{
      5, {{1, 2}, {3, 4}, {5, 6}}, 0.9, std::nullopt, {{1.f, 0.25f, 0.1f}, {false, false, true}}};
  const std::string line = FormatTrackLine(face);
  CHECK(line.find("\"point_confidence\": [1.0, 0.25, 0.1], \"hidden\": [2]") != std::string::npos);
  const TrackedFace back = ParseTrackLine(line, "x");
  REQUIRE(back.trust.confidence.size() == 3);
  CHECK(back.trust.confidence[1] == Approx(0.25));
  CHECK(back.trust.hidden == std::vector<bool>{false, false, true});
  // A line without them trusts every point; a track written without them has none.
  CHECK(ParseTrackLine(R"({"frame": 1, "points": [[1, 2]]})", "x").trust.empty());
  face.trust = {};
  CHECK(FormatTrackLine(face).find("hidden") == std::string::npos);
  auto error = [](const std::string& extra) {
    try {
      ParseTrackLine(R"({"frame": 1, "points": [[1, 2], [3, 4]], )" + extra + "}", "x");
    } catch (const RunError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error(R"("point_confidence": [1])") ==
        "x: \"point_confidence\" must be a list of one number a point");
  CHECK(error(R"("point_confidence": [1, 1.5])") == "x: \"point_confidence\" lies in 0..1");
  CHECK(error(R"("hidden": [2])") == "x: \"hidden\" must be a list of point indices from 0");
  CHECK(error(R"("hidden": [0.5])") == "x: \"hidden\" must be a list of point indices from 0");
  CHECK(error(R"("hidden": 1)") == "x: \"hidden\" must be a list of point indices");
  CHECK(error(R"("hidden": [1])").empty());
}

TEST_CASE("OpenFace CSV: padded names, 1-based frames, failed frames have no face", "[track][io]") {
  TempDir dir;
  {
    std::ofstream out(dir / "of.csv");
    out << "frame, face_id, timestamp, confidence, success";
    for (int k = 0; k < 68; ++k) out << ", x_" << k;
    for (int k = 0; k < 68; ++k) out << ", y_" << k;
    out << "\n";
    for (int f = 1; f <= 3; ++f) {
      out << f << ", 0, " << 0.04 * f << ", 0.9" << (f == 2 ? "5" : "") << ", " << (f == 2 ? 0 : 1);
      for (int k = 0; k < 68; ++k) out << ", " << 100 + k;
      for (int k = 0; k < 68; ++k) out << ", " << 200 + k + f;
      out << "\n";
    }
  }
  auto reader = OpenTrack(dir / "of.csv");
  CHECK(reader->points() == 68);
  const auto f0 = reader->ForFrame(0);
  REQUIRE(f0);
  CHECK(f0->points[5] == cv::Point2d(105, 206));
  CHECK(f0->confidence == Approx(0.9));
  CHECK_FALSE(reader->ForFrame(1));  // success 0
  REQUIRE(reader->ForFrame(2));
  std::ofstream(dir / "bad.csv") << "frame, success\n1, 1\n";
  CHECK_THROWS_WITH(OpenTrack(dir / "bad.csv"),
                    Catch::Contains("no x_0.., y_0.. landmark columns"));
}

TEST_CASE("A folder of 300-VW .pts files: 000001.pts is frame 0", "[track][io]") {
  TempDir dir;
  CHECK_THROWS_WITH(OpenTrack(dir.path().string()), Catch::Contains("no .pts files"));
  CHECK_THROWS_WITH(OpenTrack(dir / "x.txt"), Catch::Contains("no such file"));
  // The shipped photo's points as frames 0 and 2 of a 300-VW folder (1-based files).
  const Points points = testing::LoadTestPhoto(testing::kShippedPhoto).points;
  WritePts(dir / "000001.pts", points, 1);
  WritePts(dir / "000003.pts", points, 1);
  auto written = OpenTrack(dir.path().string(), 1);
  const auto first = written->ForFrame(0);
  REQUIRE(first);
  REQUIRE(first->points.size() == 68);
  CHECK(cv::norm(first->points[30] - points[30]) < 1e-3);
  CHECK_FALSE(written->ForFrame(1));
  CHECK(written->ForFrame(2));
  // The research annotations of a real 300-VW clip, when present.
  SKIP_WITHOUT_RESEARCH_FACES();
  const std::string annot = testing::ResearchFacesDir() + "/300vw/401/annot";
  auto reader = OpenTrack(annot, 1);
  CHECK_FALSE(reader->ForFrame(0));
  const auto f = reader->ForFrame(730);  // 000731.pts
  REQUIRE(f);
  CHECK(f->points.size() == 68);
  CHECK(reader->ForFrame(731));
}

}  // namespace retarget
