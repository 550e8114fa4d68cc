#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "face/head_pose.h"
#include "stages/orient/head_orientation.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/rig_model.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/blend_weights.h"
#include "stages/synthesize/face_synthesizer.h"
#include "stages/synthesize/texture_mapper.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

cv::Mat Noise(cv::Size size, int seed) {
  cv::Mat image(size, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(image, image, {5, 5}, 1.5);  // smooth enough for bilinear to agree
  return image;
}

// 255 inside triangle t of `points` (shrunk by `inset` px), 0 elsewhere.
cv::Mat Inside(cv::Size size, const Points& points, const Triangle& t, int inset) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  std::vector<cv::Point> poly;
  for (int i = 0; i < 3; ++i) poly.emplace_back(cv::Point(points[t[i]]));
  cv::fillConvexPoly(mask, poly, 255);
  if (inset > 0) cv::erode(mask, mask, cv::Mat(), {-1, -1}, inset);
  return mask;
}

}  // namespace

TEST_CASE("A known affine warp matches cv::warpAffine inside the triangle", "[synthesize]") {
  const cv::Mat source = Noise({200, 200}, 1);
  const Points src = {{20, 30}, {180, 40}, {60, 170}};
  const Points dst = {{50, 20}, {240, 90}, {30, 200}};
  const std::vector<Triangle> mesh = {{0, 2, 1}};  // negative area on screen: front-facing
  REQUIRE(SignedArea(src, mesh[0]) < 0);
  TextureMapper mapper({{source, src}}, mesh);
  const SynthesizedFace face = mapper.Synthesize({dst, {}, {{0, 1.0}}, {300, 260}});
  REQUIRE(face.drawn == 1);
  const cv::Point2f f[3] = {cv::Point2f(src[0]), cv::Point2f(src[1]), cv::Point2f(src[2])};
  const cv::Point2f t[3] = {cv::Point2f(dst[0]), cv::Point2f(dst[1]), cv::Point2f(dst[2])};
  cv::Mat expected;
  cv::warpAffine(source, expected, cv::getAffineTransform(f, t), {300, 260}, cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  cv::Mat got = cv::Mat::zeros(260, 300, CV_8UC3);
  face.bgr.copyTo(got(face.roi));
  const cv::Mat inside = Inside({300, 260}, dst, mesh[0], 2);
  cv::Mat diff;
  cv::absdiff(got, expected, diff);
  int worst = 0;
  for (int y = 0; y < 260; ++y)
    for (int x = 0; x < 300; ++x)
      if (inside.at<uchar>(y, x))
        for (int c = 0; c < 3; ++c) worst = std::max<int>(worst, diff.at<cv::Vec3b>(y, x)[c]);
  const cv::Scalar mean_diff = cv::mean(diff, inside);
  CHECK((mean_diff[0] + mean_diff[1] + mean_diff[2]) / 3 < 0.5);
  CHECK(worst <= 2);
  // Outside the triangle nothing is textured.
  cv::Mat mask = cv::Mat::zeros(260, 300, CV_8U);
  face.mask.copyTo(mask(face.roi));
  cv::Mat outside;
  cv::bitwise_and(mask, 255 - Inside({300, 260}, dst, mesh[0], -1), outside);
  cv::dilate(Inside({300, 260}, dst, mesh[0], 0), inside, cv::Mat(), {-1, -1}, 2);
  cv::bitwise_and(mask, 255 - inside, outside);
  CHECK(cv::countNonZero(outside) == 0);
}

TEST_CASE("Reverse triangles are culled; overlaps go to the nearer triangle", "[synthesize]") {
  // A turned head: the far cheek's triangles face away.
  const Points frontal = ProjectFace(Ibug68MeanFace(), {0, 0, 0}, 2, {200, 200});
  const auto mesh = AutoTriangles(frontal, Ibug68Outline());
  const cv::Mat texture = Noise({400, 400}, 2);
  TextureMapper mapper({{texture, frontal}}, mesh);
  const HeadAngles turned{70, 0, 0};
  const Points target = ProjectFace(Ibug68MeanFace(), turned, 2, {200, 200});
  const cv::Matx33d r = RotationFromAngles(turned);
  std::vector<double> depth;
  for (const auto& p : Ibug68MeanFace()) depth.push_back((r * cv::Vec3d(p.x, p.y, p.z))[2]);
  const SynthesizedFace face = mapper.Synthesize({target, depth, {{0, 1.0}}, {400, 400}});
  CHECK(face.culled > 5);
  CHECK(face.drawn + face.culled == static_cast<int>(mesh.size()));
  for (int y = 0; y < face.triangles.rows; ++y)
    for (int x = 0; x < face.triangles.cols; ++x) {
      const int t = face.triangles.at<int>(y, x);
      if (t >= 0) REQUIRE(SignedArea(target, mesh[t]) < 0);
    }

  // Two front-facing triangles overlapping: the nearer one wins wherever they overlap,
  // whichever comes first in the mesh.
  const Points pts = {{10, 10}, {10, 90}, {90, 50}, {30, 10}, {30, 90}, {110, 50}};
  const std::vector<Triangle> two = {{0, 1, 2}, {3, 4, 5}};
  REQUIRE(SignedArea(pts, two[0]) < 0);
  REQUIRE(SignedArea(pts, two[1]) < 0);
  TextureMapper overlap({{cv::Mat(120, 120, CV_8UC3, cv::Scalar::all(100)), pts}}, two);
  for (int near : {0, 1}) {
    std::vector<double> d(6, 10.0);
    for (int i = 0; i < 3; ++i) d[two[near][i]] = 1.0;
    const SynthesizedFace f = overlap.Synthesize({pts, d, {{0, 1.0}}, {120, 120}});
    CHECK(f.triangles.at<int>(50 - f.roi.y, 50 - f.roi.x) == near);
  }
}

TEST_CASE("A triangle turned away in a source takes its texture from the others", "[synthesize]") {
  const Points good = {{10, 10}, {10, 90}, {90, 50}};
  const Points reversed = {{10, 10}, {90, 50}, {10, 90}};
  const std::vector<Triangle> mesh = {{0, 1, 2}};
  REQUIRE(SignedArea(good, mesh[0]) < 0);
  REQUIRE(SignedArea(reversed, mesh[0]) > 0);
  const cv::Mat red(100, 100, CV_8UC3, cv::Scalar(0, 0, 255));
  const cv::Mat blue(100, 100, CV_8UC3, cv::Scalar(255, 0, 0));
  TextureMapper mapper({{red, good}, {blue, reversed}}, mesh);
  const SynthesizedFace f = mapper.Synthesize({good, {}, {{0, 0.3}, {1, 0.7}}, {100, 100}});
  CHECK(f.bgr.at<cv::Vec3b>(50 - f.roi.y, 40 - f.roi.x) == cv::Vec3b(0, 0, 255));
  TextureMapper both({{red, good}, {blue, good}}, mesh);
  const SynthesizedFace g = both.Synthesize({good, {}, {{0, 0.25}, {1, 0.75}}, {100, 100}});
  const cv::Vec3b mixed = g.bgr.at<cv::Vec3b>(50 - g.roi.y, 40 - g.roi.x);
  CHECK(mixed[0] == Approx(191).margin(1));
  CHECK(mixed[2] == Approx(64).margin(1));
  // NaN points: nothing is drawn, nothing crashes.
  CHECK(mapper.Synthesize({{{NAN, 1}, {2, 3}, {4, 5}}, {}, {{0, 1}}, {100, 100}}).roi.empty());
  // Entirely off the canvas: empty.
  CHECK(mapper.Synthesize({{{500, 500}, {500, 590}, {590, 550}}, {}, {{0, 1}}, {100, 100}})
            .roi.empty());
}

TEST_CASE("Blending weights follow pose and expression similarity", "[synthesize][blend]") {
  const std::vector<cv::Matx33d> rotations = {
      RotationFromAngles({-20, 0, 0}), RotationFromAngles({20, 0, 0}),
      RotationFromAngles({-20, 0, 0}), RotationFromAngles({20, 0, 0})};
  const std::vector<int> expressions = {0, 0, 1, 1};
  BlendOptions options;
  // Halfway between the poses, all neutral: the two neutral photos share equally.
  auto w = BlendWeights(rotations, expressions, RotationFromAngles({0, 0, 0}), {1.0, 0.0}, options);
  REQUIRE(w.size() == 2);
  CHECK(w[0].weight == Approx(0.5));
  // Inverse square of the angle difference: at yaw 10, 10 and 30 degrees away -> 9:1.
  w = BlendWeights(rotations, expressions, RotationFromAngles({10, 0, 0}), {1.0, 0.0}, options);
  CHECK(w[0].photo == 1);
  CHECK(w[0].weight / w[1].weight == Approx((900.0 + 4) / (100.0 + 4)).epsilon(1e-6));
  // An exact match does not divide by zero, and each expression gets its mixing share.
  w = BlendWeights(rotations, expressions, RotationFromAngles({20, 0, 0}), {0.4, 0.6}, options);
  double neutral = 0, smile = 0;
  for (const auto& s : w) (expressions[s.photo] == 0 ? neutral : smile) += s.weight;
  CHECK(neutral == Approx(0.4));
  CHECK(smile == Approx(0.6));
  // max_sources keeps the heaviest.
  options.max_sources = 1;
  w = BlendWeights(rotations, expressions, RotationFromAngles({18, 0, 0}), {0.4, 0.6}, options);
  REQUIRE(w.size() == 1);
  CHECK(w[0].photo == 3);
  CHECK(w[0].weight == Approx(1.0));
  // Negative mixing weights give no texture.
  options.max_sources = 4;
  w = BlendWeights(rotations, expressions, RotationFromAngles({0, 0, 0}), {1.2, -0.2}, options);
  for (const auto& s : w) CHECK(expressions[s.photo] == 0);
}

TEST_CASE("A photo joins and leaves the heaviest few at no weight", "[synthesize][blend]") {
  // Four photos, three kept: as the head turns, the fourth heaviest changes, and the photo
  // that leaves must fade out, not switch off (its texture popped out of the face).
  const std::vector<cv::Matx33d> rotations = {
      RotationFromAngles({-30, 0, 0}), RotationFromAngles({-10, 0, 0}),
      RotationFromAngles({10, 0, 0}), RotationFromAngles({30, 0, 0})};
  const std::vector<int> expressions = {0, 0, 0, 0};
  BlendOptions options;
  options.max_sources = 3;
  constexpr double kStepDeg = 0.25;
  // Smooth weights move by about a hundredth per quarter degree here; a switch moved by 0.1.
  constexpr double kMaxChange = 0.03;
  std::vector<double> before;
  double worst = 0;
  for (double yaw = -35; yaw <= 35; yaw += kStepDeg) {
    const auto w =
        BlendWeights(rotations, expressions, RotationFromAngles({yaw, 0, 0}), {1.0}, options);
    REQUIRE(w.size() <= 3);
    std::vector<double> each(4, 0.0);
    for (const auto& s : w) each[s.photo] = s.weight;
    if (!before.empty())
      for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(each[i] - before[i]));
    before = each;
  }
  CHECK(worst <= kMaxChange);
  // Where one photo is far heavier than the rest, it is nearly alone as before.
  const auto at =
      BlendWeights(rotations, expressions, RotationFromAngles({30, 0, 0}), {1.0}, options);
  CHECK(at[0].photo == 3);
  CHECK(at[0].weight > 0.9);
}

TEST_CASE("Without angles, two photos blend by where the view lies between theirs",
          "[synthesize][blend]") {
  TempDir dir;
  const Rig rig = LoadRig(WriteTwoPhotoCustomRig(dir.path() / "r").string());
  const RigModel model = PrepareRig(rig);
  REQUIRE(model.orientation_source == OrientationSource::kTwoViews);
  const FaceSynthesizer synthesizer(rig, model, {});
  const auto weight_of_a = [&](double yaw) {
    const Points points = ProjectFace(ExpressionFace("neutral"), {yaw, 0, 0}, 1.6, {160, 160});
    const Orientation o = OrientHead(rig, model, points, {1.0});
    const SynthesizedFace face = synthesizer.Render(UniformShape(points, {1.0}), {320, 320}, o);
    double a = 0;
    for (const auto& src : face.sources) a += src.photo == 0 ? src.weight : 0;
    return a;
  };
  CHECK(weight_of_a(-20) > 0.95);                     // photo a's own view
  CHECK(weight_of_a(0) == Approx(0.5).margin(0.02));  // halfway
  CHECK(weight_of_a(-10) > 0.7);
  CHECK(weight_of_a(20) < 0.05);
  // The views' angle in the basis is symmetric and grows as they part.
  const PoseBasis& basis = model.bases[0];
  const auto coefficients = [&](double yaw) {
    return basis.Fit(ProjectFace(ExpressionFace("neutral"), {yaw, 0, 0}, 1.6, {160, 160}));
  };
  CHECK(ViewAngleDeg(coefficients(-20), basis.PhotoCoefficients(0)) < 0.01);
  CHECK(ViewAngleDeg(coefficients(0), basis.PhotoCoefficients(0)) ==
        Approx(ViewAngleDeg(coefficients(0), basis.PhotoCoefficients(1))).epsilon(0.01));
  CHECK(ViewAngleDeg(coefficients(10), basis.PhotoCoefficients(0)) >
        ViewAngleDeg(coefficients(0), basis.PhotoCoefficients(0)));
}

}  // namespace retarget
