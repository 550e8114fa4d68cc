#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "base/error.h"
#include "stages/rig/triangulation.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {

TEST_CASE("Auto triangles on real 68-point faces: one orientation, inside the outline, no slivers",
          "[rig][triangles]") {
  for (const std::string& name : testing::RealPhotos()) {
    INFO(name);
    const testing::TestPhoto photo = testing::LoadTestPhoto(name);
    const Points& shape = photo.points;
    const auto mesh = AutoTriangles(shape, Ibug68Outline());
    CHECK(mesh.size() > 90);  // 68 points with 17 + 10 on the outline: ~100 triangles
    CHECK(mesh.size() < 120);
    CHECK(CheckTriangles(shape, mesh).empty());
    for (const auto& t : mesh) CHECK(SignedArea(shape, t) < 0);
    if (name == testing::kShippedPhoto && std::getenv("RETARGET_TEST_PICTURES")) {
      cv::Mat image = photo.image.clone();
      for (const auto& t : mesh)
        for (int i = 0; i < 3; ++i)
          cv::line(image, shape[t[i]], shape[t[(i + 1) % 3]], {0, 255, 0}, 1, cv::LINE_AA);
      cv::imwrite(std::string(std::getenv("RETARGET_TEST_PICTURES")) + "/mesh.png", image);
    }
  }
}

TEST_CASE("Mesh coverage tells real faces from mirrored and collapsed shapes", "[rig][triangles]") {
  const Points reference = testing::LoadTestPhoto(testing::kShippedPhoto).points;
  const auto mesh = AutoTriangles(reference, Ibug68Outline());
  for (const std::string& name : testing::RealPhotos()) {
    INFO(name);
    const Points face = testing::LoadTestPhoto(name).points;
    const double c = MeshCoverage(face, mesh);
    CHECK(c < -0.3);  // the rig's sign, about half the box
    CHECK(c > -0.9);
    Points mirrored = face, line = face, point = face, partial = face;
    for (auto& p : mirrored) p.x = -p.x;
    for (auto& p : line) p.y = 0.5 * p.x + 3;
    for (auto& p : point) p = face[30];
    CHECK(MeshCoverage(mirrored, mesh) == Approx(-c));
    CHECK(std::abs(MeshCoverage(line, mesh)) < 1e-9);
    CHECK(MeshCoverage(point, mesh) == 0);
    for (int k = 0; k < 17; ++k) partial[k] = {NAN, NAN};  // no jaw: fewer triangles count
    int all = 0, known = 0;
    MeshCoverage(face, mesh, &all);
    MeshCoverage(partial, mesh, &known);
    CHECK(all == int(mesh.size()));
    CHECK(known < all);
    CHECK(MeshCoverage(partial, mesh) < -0.3);
  }
}

TEST_CASE("The mean shape of similar views is the shape", "[rig][triangles]") {
  const Points a = {{0, 0}, {10, 0}, {0, 10}, {10, 12}};
  Points b;
  for (const auto& p : a)
    b.emplace_back(2 * (0.8 * p.x - 0.6 * p.y) + 5, 2 * (0.6 * p.x + 0.8 * p.y) - 3);
  const Points mean = MeanShape({a, b});
  for (size_t k = 0; k < a.size(); ++k) CHECK(cv::norm(mean[k] - a[k]) < 1e-9);
}

TEST_CASE("Triangle files and mesh checks name what is wrong", "[rig][triangles]") {
  CHECK(ParseTriangles("0 1 2\n# comment\n1 2 3  # tail\n", "t.txt", 4).size() == 2);
  CHECK_THROWS_WITH(ParseTriangles("0 1 9\n", "t.txt", 4),
                    "t.txt: line 1: point 9 does not exist (the rig has 4 points)");
  CHECK_THROWS_WITH(ParseTriangles("0 1\n", "t.txt", 4),
                    "t.txt: line 1: expected three point indices 'i j k'");
  CHECK_THROWS_WITH(ParseTriangles("0 x 1\n", "t.txt", 4),
                    "t.txt: line 1: 'x' is not a point index");
  CHECK_THROWS_WITH(ParseTriangles("1 1 2\n", "t.txt", 4),
                    "t.txt: line 1: a triangle needs three different points");
  CHECK_THROWS_WITH(ParseTriangles("\n", "t.txt", 4), "t.txt: no triangles");
  const Points shape = {{0, 0}, {10, 0}, {0, 10}, {10, 10}, {5, 0}};
  const auto problems = CheckTriangles(shape, {{0, 2, 1}, {1, 2, 3}, {3, 2, 1}, {0, 4, 1}});
  REQUIRE(problems.size() == 2);
  CHECK(problems[0] == "triangle 2 (3 2 1): inverted (its points go round the other way)");
  CHECK(problems[1] == "triangle 3 (0 4 1): degenerate (no area)");
}

TEST_CASE("The share of a motion at which a triangle folds is exact and moves with the motion",
          "[rig][triangles]") {
  // One triangle, its apex pushed down through its base: the area goes 1 -> 0 at 10 px.
  const Points rest = {{0, 0}, {20, 0}, {10, -10}};
  const std::vector<Triangle> mesh = {{0, 1, 2}};
  const auto down = [](double px) { return Points{{0, 0}, {0, 0}, {0, px}}; };
  // Folding at 10 px: a motion of 5 px gets there at twice itself, one of 40 at a quarter;
  // a least area of 5% is reached at 9.5 px.
  CHECK(FoldingShare(rest, down(5), mesh, 0.0, 3.0) == Approx(2.0));
  CHECK(FoldingShare(rest, down(40), mesh, 0.0, 3.0) == Approx(0.25));
  CHECK(FoldingShare(rest, down(40), mesh, 0.05, 3.0) * 40 == Approx(9.5));
  CHECK(FoldingShare(rest, down(2), mesh, 0.0, 3.0) == Approx(3.0));  // not within reach
  // Eased as the fitter eases a motion (all of it while a fold takes 1.5 times as much, in
  // proportion nearer): the drawn motion never falls back as the asked one grows (halving it
  // at the fold made it fall from 9.9 to 6 px as the asked went from 9.9 to 12).
  const auto drawn = [&](double px) {
    return px * FoldingShare(rest, down(px), mesh, 0.0, 1.5) / 1.5;
  };
  double before = drawn(1.0);
  for (double px = 1.0; px <= 40.0; px += 0.1) {
    CHECK(drawn(px) >= before - 1e-9);
    before = drawn(px);
  }
  CHECK(drawn(5) == Approx(5));
  CHECK(drawn(40) == Approx(10 / 1.5));
  // A motion that grows the triangle, or slides it whole, never folds it.
  CHECK(FoldingShare(rest, down(-30), mesh, 0.0, 3.0) == Approx(3.0));
  CHECK(FoldingShare(rest, Points(3, {7, 3}), mesh, 0.0, 3.0) == Approx(3.0));
  // Degenerate triangles on the rest shape have no side to keep.
  CHECK(FoldingShare({{0, 0}, {1, 0}, {2, 0}}, down(50), mesh, 0.0, 3.0) == Approx(3.0));
}

}  // namespace retarget
