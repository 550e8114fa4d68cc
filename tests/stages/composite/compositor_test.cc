#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "stages/composite/compositor.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/triangulation.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// A synthesized face: the mean face's mesh textured with a flat colour.
SynthesizedFace FlatFace(const Points& points, cv::Size canvas, cv::Scalar colour) {
  const cv::Mat texture(canvas, CV_8UC3, colour);
  TextureMapper mapper({{texture, points}}, AutoTriangles(points, Ibug68Outline()));
  return mapper.Synthesize({points, {}, {{0, 1.0}}, canvas});
}

}  // namespace

TEST_CASE("Compositing changes the face and nothing outside its mask", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {10, 0, 0}, 2.0, {200, 200});
  const SynthesizedFace face = FlatFace(points, canvas, {40, 90, 200});
  cv::Mat original(canvas, CV_8UC3);
  cv::randu(original, 0, 255);
  for (BlendMode mode : {BlendMode::kFeather, BlendMode::kPoisson}) {
    for (bool correct : {false, true}) {
      INFO("mode " << int(mode) << " colour " << correct);
      cv::Mat image = original.clone();
      CompositeOptions options;
      options.mode = mode;
      options.color_correct = correct;
      const CompositeResult r = CompositeFace(image, face, points, Ibug68Outline(), options);
      REQUIRE_FALSE(r.roi.empty());
      // Outside the outline polygon every pixel is the original's, exactly.
      cv::Mat inside = cv::Mat::zeros(canvas, CV_8U);
      std::vector<cv::Point> polygon;
      for (int i : Ibug68Outline()) polygon.emplace_back(cv::Point(points[i]));
      cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{polygon}, 255);
      cv::dilate(inside, inside, cv::Mat(), {-1, -1}, 1);
      cv::Mat diff;
      cv::absdiff(image, original, diff);
      cv::Mat changed;
      cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
      changed.setTo(0, inside);
      CHECK(cv::countNonZero(changed) == 0);
      // The centre of the face was replaced.
      const cv::Point nose(points[30]);
      CHECK(cv::norm(cv::Vec3d(diff.at<cv::Vec3b>(nose))) > 20);
    }
  }
  // Feathering: alpha rises from 0 at the mask's edge to 1 inside it.
  cv::Mat image = original.clone();
  const CompositeResult r = CompositeFace(image, face, points, Ibug68Outline(), {});
  double lo = 0, hi = 0;
  cv::minMaxLoc(r.alpha, &lo, &hi);
  CHECK(lo == 0);
  CHECK(hi == Approx(1).margin(1e-3));
  // Opacity scales alpha (fades), and 0 changes nothing.
  image = original.clone();
  CompositeFace(image, face, points, Ibug68Outline(), {}, 0.0);
  CHECK(cv::norm(image, original, cv::NORM_INF) == 0);
}

TEST_CASE("Colour correction takes the reference's tone under the face", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 200});
  const SynthesizedFace face = FlatFace(points, canvas, {60, 110, 200});  // orange skin
  cv::Mat image(canvas, CV_8UC3, cv::Scalar(170, 180, 190));              // pale grey
  CompositeOptions options;
  options.feather_px = 0;
  CompositeFace(image, face, points, Ibug68Outline(), options);
  const cv::Vec3b centre = image.at<cv::Vec3b>(cv::Point(points[29]));
  CHECK(std::abs(centre[0] - 170) < 12);
  CHECK(std::abs(centre[2] - 190) < 12);
}

}  // namespace retarget
