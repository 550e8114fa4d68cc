// Loading and validating rig folders (docs/rig.md), on synthetic rigs.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <fstream>
#include <regex>

#include "base/error.h"
#include "stages/rig/rig.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// The ConfigError message of loading `folder`, or "" when it loads.
std::string LoadErrorAsIs(const fs::path& folder, const RigLoadOptions& options = {}) {
  try {
    LoadRig(folder.string(), options);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// The same without the position in rig.yaml ("line 3, column 7: "), which the reader adds
// wherever the document has one.
std::string LoadError(const fs::path& folder, const RigLoadOptions& options = {}) {
  static const std::regex position("line [0-9]+, column [0-9]+: ");
  return std::regex_replace(LoadErrorAsIs(folder, options), position, "");
}

void Append(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::app) << text;
}

void Replace(const fs::path& file, const std::string& from, const std::string& to) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  std::ofstream(file) << text;
}

}  // namespace

TEST_CASE("A valid rig loads with its points, mesh and defaults", "[rig][load]") {
  TempDir dir;
  const auto written = WriteSyntheticRig(dir.path() / "subject", TwoPoseRig());
  const Rig rig = LoadRig((dir.path() / "subject").string());
  CHECK(rig.n_points == 68);
  CHECK(rig.expressions == std::vector<std::string>{"neutral", "smile"});
  REQUIRE(rig.photos.size() == 4);
  CHECK(rig.photos[3].expression == 1);
  CHECK(rig.photos[3].points_file == "smile_right.pts");
  CHECK(cv::norm(rig.photos[1].points[30] - written[1][30]) < 1e-3);
  CHECK(rig.photos[0].image.size() == cv::Size(320, 320));
  CHECK(rig.rigid_points == DefaultRigidPoints(PointScheme::kIbug68, 68));
  CHECK(rig.triangles.size() > 90);
  CHECK(rig.warnings.empty());
  CHECK(rig.PhotosOf(0) == std::vector<int>{0, 1});
}

TEST_CASE("A photo's .pts may give the irises' centres after the 68 points", "[rig][load]") {
  TempDir dir;
  const auto written = WriteSyntheticRig(dir.path() / "subject", TwoPoseRig());
  Points with_irises = written[0];
  with_irises.push_back({100.5, 120.25});
  with_irises.push_back({180, 121});
  WritePts((dir.path() / "subject" / "neutral_left.pts").string(), with_irises, 0);
  const Rig rig = LoadRig((dir.path() / "subject").string());
  CHECK(rig.n_points == 68);
  REQUIRE(rig.photos[0].points.size() == 68);
  CHECK(rig.photos[0].irises[0] == cv::Point2d(100.5, 120.25));
  CHECK(rig.photos[0].irises[1] == cv::Point2d(180, 121));
  CHECK_FALSE(IsKnown(rig.photos[1].irises[0]));  // not given: found in the image
}

TEST_CASE("Rig problems are refused naming the file, key and reason", "[rig][load][row17]") {
  TempDir dir;
  const fs::path rig = dir.path() / "subject";
  const fs::path yaml = rig / "rig.yaml";
  const std::string prefix = yaml.string() + ": ";
  WriteSyntheticRig(rig, TwoPoseRig());

  SECTION("missing folder and rig.yaml") {
    CHECK(LoadError(dir.path() / "nobody") ==
          (dir.path() / "nobody").string() + ": no such rig folder");
    fs::remove(yaml);
    CHECK(LoadError(rig) == prefix + "no such file");
  }
  SECTION("unknown key, with a suggestion") {
    Append(yaml, "rigid_point: [1, 2, 3, 4]\n");
    CHECK(LoadError(rig).rfind(prefix + "rigid_point: unknown key (did you mean 'rigid_points'?)",
                               0) == 0);
    // Where it is: the last line of the file, as the configuration's messages say it.
    const auto lines = ReadLines(yaml);
    CHECK(LoadErrorAsIs(rig).rfind(
              fmt::format("{}line {}, column 1: rigid_point", prefix, lines.size()), 0) == 0);
  }
  SECTION("an image entry with an unknown key") {
    Replace(yaml, "{file: smile_left.png,", "{fiel: x, file: smile_left.png,");
    CHECK(LoadError(rig).rfind(prefix + "images[2].fiel: unknown key (did you mean 'file'?)", 0) ==
          0);
  }
  SECTION("one photo in a custom scheme, which has no mean face to take a depth from") {
    WriteSyntheticRig(rig, {{"front.png", "neutral", {0, 0, 0}}});
    MakeCustomScheme(rig);
    CHECK(LoadError(rig).rfind(prefix + "images: scheme custom needs two or more photos", 0) == 0);
  }
  SECTION("missing image") {
    fs::remove(rig / "smile_left.png");
    CHECK(LoadError(rig) == prefix + "images[2].file: smile_left.png: no such file");
  }
  SECTION("corrupt image") {
    std::ofstream(rig / "smile_left.png") << "not a png";
    CHECK(LoadError(rig) == prefix + "images[2].file: smile_left.png: cannot be read as an image");
  }
  SECTION("missing points without a detector") {
    fs::remove(rig / "neutral_right.pts");
    CHECK(LoadError(rig).rfind(
              prefix + "images[1]: neutral_right.pts: no such file (run 'retarget rig landmarks",
              0) == 0);
  }
  SECTION("missing points with a detector") {
    fs::remove(rig / "neutral_right.pts");
    const Points fixed = ReadPts((rig / "neutral_left.pts").string(), 0);
    RigLoadOptions options;
    options.detector = [&](const cv::Mat&) {
      return ProjectFace(ExpressionFace("neutral"), {20, 0, 0}, 1.6, {160, 160});
    };
    const Rig loaded = LoadRig(rig.string(), options);
    CHECK(loaded.photos[1].points_detected);
    CHECK_FALSE(loaded.photos[0].points_detected);
  }
  SECTION("wrong point count") {
    WritePts((rig / "smile_right.pts").string(), Points(67, {10, 10}), 0);
    CHECK(LoadError(rig) == prefix +
                                "images[3]: smile_right.pts has 67 points, neutral_left.pts has "
                                "68: every photo needs the same points");
  }
  SECTION("a point outside its image") {
    Points p = ReadPts((rig / "smile_right.pts").string(), 0);
    p[12] = {400, 10};
    WritePts((rig / "smile_right.pts").string(), p, 0);
    CHECK(LoadError(rig).rfind(
              prefix +
                  "images[3]: smile_right.pts: point 12 (400.0, 10.0) is outside the 320x320 image",
              0) == 0);
  }
  SECTION("an unknown point in a rig photo") {
    Points p = ReadPts((rig / "smile_right.pts").string(), 0);
    p[5] = {NAN, NAN};
    WritePts((rig / "smile_right.pts").string(), p, 0);
    CHECK(
        LoadError(rig) ==
        prefix +
            "images[3]: smile_right.pts: point 5 is unknown (-1 -1); rig photos need every point");
  }
  SECTION("an expression not declared") {
    Replace(yaml, "expression: smile}", "expression: smiel}");
    CHECK(LoadError(rig) == prefix +
                                "images[2].expression: 'smiel' is not in expressions (neutral, "
                                "smile) (did you mean 'smile'?)");
  }
  SECTION("an expression without photos") {
    Replace(yaml, "expressions: [neutral, smile]", "expressions: [neutral, smile, angry]");
    CHECK(LoadError(rig) == prefix + "expressions: 'angry' has no photo in images");
  }
  SECTION("an expression whose photos are all in one pose") {
    WriteSyntheticRig(rig, {{"a.png", "neutral", {-20, 0, 0}},
                            {"b.png", "neutral", {20, 0, 0}},
                            {"c.png", "smile", {10, 0, 0}},
                            {"d.png", "smile", {10, 0, 5}}});
    CHECK(LoadError(rig).rfind(prefix + "expressions: 'smile': its photos are all in one pose",
                               0) == 0);
  }
  SECTION("an expression with one photo is accepted with a warning") {
    WriteSyntheticRig(rig, {{"a.png", "neutral", {-20, 0, 0}},
                            {"b.png", "neutral", {20, 0, 0}},
                            {"c.png", "smile", {10, 0, 0}}});
    const Rig loaded = LoadRig(rig.string());
    REQUIRE(loaded.warnings.size() == 1);
    CHECK(loaded.warnings[0].rfind("expression 'smile' has one photo", 0) == 0);
  }
  SECTION("poses too close for a stable basis are accepted with a warning") {
    WriteSyntheticRig(rig, {{"a.png", "neutral", {-20, 0, 0}},
                            {"b.png", "neutral", {20, 0, 0}},
                            {"c.png", "smile", {-2.5, 0, 0}},
                            {"d.png", "smile", {2.5, 0, 0}}});
    const Rig loaded = LoadRig(rig.string());
    REQUIRE(loaded.warnings.size() == 1);
    CHECK(loaded.warnings[0].rfind("expression 'smile': its poses are close together", 0) == 0);
  }
  SECTION("wrong scheme and origin values") {
    Replace(yaml, "scheme: ibug68", "scheme: ibug");
    CHECK(LoadError(rig) ==
          prefix + "scheme: 'ibug' is not one of ibug68, custom (did you mean 'ibug68'?)");
  }
  SECTION("points_origin out of range") {
    Replace(yaml, "points_origin: 0", "points_origin: 2");
    CHECK(LoadError(rig) == prefix + "points_origin: 2 is out of range [0, 1]");
  }
  SECTION("rigid points out of range or too few") {
    Append(yaml, "rigid_points: [27, 28, 99]\n");
    CHECK(LoadError(rig) == prefix + "rigid_points[2]: 99 is out of range [0, 67]");
  }
  SECTION("control points that do not pair up") {
    Append(yaml, "control_points: {indices: [36, 45, 30, 0], xyz: [[1, 2, 3]]}\n");
    CHECK(LoadError(rig) == prefix + "control_points: 4 indices but 1 xyz triples");
  }
  SECTION("a triangle file with a degenerate triangle") {
    std::ofstream(rig / "mesh.txt") << "36 39 42\n27 28 29\n";
    Replace(yaml, "triangles: auto", "triangles: mesh.txt");
    CHECK(LoadError(rig) ==
          prefix +
              "triangles: mesh.txt: line 2 (27 28 29): degenerate (its points lie on a line in "
              "the photos)");
  }
  SECTION("a triangle file pointing at a missing point") {
    std::ofstream(rig / "mesh.txt") << "36 39 420\n";
    Replace(yaml, "triangles: auto", "triangles: mesh.txt");
    CHECK(LoadError(rig) ==
          prefix + "triangles: mesh.txt: line 1: point 420 does not exist (the rig has 68 points)");
  }
  SECTION("ibug68 with another point count") {
    for (const char* n : {"neutral_left", "neutral_right", "smile_left", "smile_right"})
      WritePts((rig / (std::string(n) + ".pts")).string(), Points(20, {10, 10}), 0);
    CHECK(LoadError(rig).rfind(
              prefix + "images[0]: neutral_left.pts has 20 points; scheme ibug68 has 68", 0) == 0);
  }
  SECTION("broken YAML") {
    std::ofstream(yaml) << "version: 1\nimages: [\n";
    CHECK(LoadErrorAsIs(rig).rfind(prefix + "line", 0) == 0);
  }
}

}  // namespace retarget
