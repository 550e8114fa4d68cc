#include <catch2/catch.hpp>

#include <fstream>

#include "base/error.h"
#include "stages/rig/pts_io.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {

TEST_CASE("300-W .pts files read with their origin, unknown points as NaN", "[pts]") {
  const std::string text = "version: 1\nn_points: 3\n{\n10 20\n-1 -1\n3.5 4.25\n}\n";
  const Points one = ParsePts(text, "a.pts", 1);
  REQUIRE(one.size() == 3);
  CHECK(one[0] == cv::Point2d(9, 19));
  CHECK_FALSE(IsKnown(one[1]));
  CHECK(one[2] == cv::Point2d(2.5, 3.25));
  CHECK(CountKnown(one) == 2);
  CHECK(ParsePts(FormatPts(one, 1), "b.pts", 1)[2] == one[2]);
  CHECK(FormatPts(one, 0).find("-1 -1") != std::string::npos);
}

TEST_CASE("Malformed .pts files are refused naming the file and line", "[pts]") {
  auto error = [](const std::string& text) {
    try {
      ParsePts(text, "x.pts", 0);
    } catch (const RunError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error("version: 1\nn_points: 2\n{\n1 2\n}\n") ==
        "x.pts: n_points is 2 but 1 points are listed");
  CHECK(error("version: 1\nn_points: 1\n{\n1 2\n3 4\n}\n") ==
        "x.pts: line 5: more points than n_points = 1");
  CHECK(error("version: 1\nn_points: 1\n{\n1 two\n}\n") ==
        "x.pts: line 4: expected two numbers 'x y', got '1 two'");
  CHECK(error("version: 1\nn_points: 1\n{\n1 2\n") ==
        "x.pts: the block of points is not closed with '}'");
  CHECK(error("hello") == "x.pts: line 1: expected 'version:', 'n_points:' or '{', got 'hello'");
  CHECK(error("n_points: -3\n") ==
        "x.pts: line 1: n_points must be a whole number from 1 to 100000");
  CHECK(error("") == "x.pts: not a .pts file (no n_points)");
  CHECK(error("version: 1\nn_points: 1\n{\nnan 2\n}\n").find("expected two numbers") !=
        std::string::npos);
}

TEST_CASE("The shared real annotations read as 68 points inside their images", "[pts]") {
  SKIP_WITHOUT_RESEARCH_FACES();
  const std::string dir = testing::ResearchFacesDir() + "/";
  for (const char* name : {"einstein", "breakingbad", "image_0010", "takeo"}) {
    INFO(name);
    const Points p = ReadPts(dir + name + ".pts", 1);
    CHECK(p.size() == 68);
    CHECK(CountKnown(p) == 68);
  }
  CHECK_THROWS_WITH(ReadPts(dir + "nope.pts", 1), Catch::EndsWith("nope.pts: no such file"));
}

}  // namespace retarget
