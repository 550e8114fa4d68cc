#include "face/iris.h"

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "face/face_layout.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {
namespace {

// How far the iris may be read from the truth, as a share of the eye's width.
constexpr double kGazeTolerance = 0.04;

struct Frame {
  cv::Mat gray;
  Points points;
};

Frame Generated(double gaze_x_mm, double gaze_y_mm, double blink = 0, double yaw = 0) {
  const FaceGenerator face(1);
  cv::Mat image(360, 480, CV_8UC3, cv::Scalar(90, 110, 120));
  Camera camera;
  camera.scale = 2.0;
  camera.centre = {240, 180};
  Frame f;
  f.points = face.Render(image, {yaw, 0, 0},
                         {{"gaze_x", gaze_x_mm}, {"gaze_y", gaze_y_mm}, {"blink", blink}}, camera);
  cv::cvtColor(image, f.gray, cv::COLOR_BGR2GRAY);
  return f;
}

Points Eye(const Points& p, int e) { return PickPoints(p, Ibug68Layout().eyes[e]); }

TEST_CASE("The iris is found where the generated head looks") {
  const Frame ahead = Generated(0, 0);
  for (int e = 0; e < 2; ++e) {
    const Points eye = Eye(ahead.points, e);
    const Iris iris = LocateIris(ahead.gray, eye);
    REQUIRE(iris.found());
    CHECK(iris.confidence > 0.5);
    // Looking ahead, the iris sits in the opening's middle.
    const cv::Point2d g = GazeInEye(iris.centre, eye);
    cv::Point2d middle(0, 0);
    for (const auto& p : eye) middle += GazeInEye(p, eye) * (1.0 / 6);
    CHECK(std::abs(g.x - middle.x) < kGazeTolerance);
    CHECK(std::abs(g.y - middle.y) < kGazeTolerance);
    // Its radius: 5.2 mm at 2 px per mm.
    CHECK(iris.radius == Approx(10.4).margin(2.5));
  }
  // Looking aside and down moves the reading by as much (the eye's width in mm from the
  // truth: 2 px a mm, frontal).
  for (const auto& [dx, dy] : {std::pair{3.0, 0.0}, {-3.0, 0.0}, {0.0, 1.5}, {2.5, -1.0}}) {
    const Frame looking = Generated(dx, dy);
    for (int e = 0; e < 2; ++e) {
      const Points eye = Eye(looking.points, e);
      const double width_mm = cv::norm(eye[3] - eye[0]) / 2.0;
      const Iris iris = LocateIris(looking.gray, eye), still = LocateIris(ahead.gray, eye);
      REQUIRE(iris.found());
      const cv::Point2d moved = GazeInEye(iris.centre, eye) - GazeInEye(still.centre, eye);
      INFO("gaze " << dx << ", " << dy << " mm, eye " << e);
      CHECK(moved.x == Approx(dx / width_mm).margin(kGazeTolerance));
      CHECK(moved.y == Approx(dy / width_mm).margin(kGazeTolerance));
    }
  }
}

TEST_CASE("A shut eye has no iris; a turned head's still does") {
  const Frame shut = Generated(0, 0, 1.0);
  for (int e = 0; e < 2; ++e) CHECK_FALSE(LocateIris(shut.gray, Eye(shut.points, e)).found());
  const Frame turned = Generated(2, 0, 0, 25);
  for (int e = 0; e < 2; ++e) CHECK(LocateIris(turned.gray, Eye(turned.points, e)).found());
}

TEST_CASE("The gaze in an eye goes there and back") {
  const Points eye = {{10, 20}, {14, 17}, {20, 17}, {24, 21}, {20, 23}, {14, 23}};
  const cv::Point2d g = GazeInEye({18, 19.5}, eye);
  const cv::Point2d back = PointInEye(g, eye);
  CHECK(back.x == Approx(18).margin(1e-9));
  CHECK(back.y == Approx(19.5).margin(1e-9));
  CHECK(GazeInEye(eye[0], eye).x == Approx(0).margin(1e-9));
  CHECK(GazeInEye(eye[3], eye).x == Approx(1).margin(1e-9));
}

TEST_CASE("Irises are found in real photos' open eyes") {
  for (const auto& name : RealPhotos()) {
    const TestPhoto photo = LoadTestPhoto(name);
    cv::Mat gray;
    cv::cvtColor(photo.image, gray, cv::COLOR_BGR2GRAY);
    for (int e = 0; e < 2; ++e) {
      const Points eye = Eye(photo.points, e);
      const Iris iris = LocateIris(gray, eye);
      INFO(name << " eye " << e);
      REQUIRE(iris.found());
      // Inside the opening, between the corners.
      const cv::Point2d g = GazeInEye(iris.centre, eye);
      CHECK(g.x > 0.25);
      CHECK(g.x < 0.75);
      const double upper = 0.5 * (GazeInEye(eye[1], eye).y + GazeInEye(eye[2], eye).y);
      const double lower = 0.5 * (GazeInEye(eye[4], eye).y + GazeInEye(eye[5], eye).y);
      CHECK(g.y > upper - 0.05);  // a squint's lids can sit over the centre
      CHECK(g.y < lower);
      // About 12 mm across in a 30 mm eye.
      const double width = cv::norm(eye[3] - eye[0]);
      CHECK(iris.radius / width >= 0.149);
      CHECK(iris.radius / width < 0.28);
    }
  }
}

}  // namespace

TEST_CASE("An eye closing with no iris in sight is taken for shut; one showing its iris is not") {
  const FaceLayout layout = Ibug68Layout();
  const Points rest = Generated(0, 0).points;
  const std::array<double, 2> rest_openness{EyeOpenness(Eye(rest, 0)), EyeOpenness(Eye(rest, 1))};
  // The lids half closed, as a landmark tracker reads a shut eye.
  Points half = rest;
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < 2; ++i) {
      const int upper = layout.upper_lids[e][i], lower = layout.lower_lids[e][i];
      half[upper] += 0.5 * (rest[lower] - rest[upper]);
    }
  Iris seen;
  seen.centre = Centroid(Eye(half, 1), {0, 1, 2, 3, 4, 5});
  seen.radius = 3;
  seen.confidence = 0.9;
  const std::array<Iris, 2> none{}, right_seen{Iris{}, seen};
  const std::array<double, 2> reliable{1, 1};
  // Neither eye shows an iris: both upper lids lie on the lower.
  const Points closed = WithShutEyesClosed(half, none, layout, rest_openness, reliable);
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < 2; ++i)
      CHECK(cv::norm(closed[layout.upper_lids[e][i]] - half[layout.lower_lids[e][i]]) < 1e-9);
  // The right eye's iris shows: half-closed eyes (a squint, a look down), left as they read,
  // the left eye's missing iris taken for the finder's miss, not a wink.
  CHECK(WithShutEyesClosed(half, right_seen, layout, rest_openness, reliable) == half);
  // Unless the right eye's iris is seldom found while open: then it says nothing of the left.
  const Points left_shut = WithShutEyesClosed(half, right_seen, layout, rest_openness, {1.0, 0.0});
  for (int i = 0; i < 2; ++i) {
    CHECK(cv::norm(left_shut[layout.upper_lids[0][i]] - half[layout.lower_lids[0][i]]) < 1e-9);
    CHECK(left_shut[layout.upper_lids[1][i]] == half[layout.upper_lids[1][i]]);
  }
  // Open eyes are never closed, iris or none; and without a rest nothing is known.
  CHECK(WithShutEyesClosed(rest, none, layout, rest_openness, reliable) == rest);
  const std::array<double, 2> unknown{NAN, NAN};
  CHECK(WithShutEyesClosed(half, none, layout, unknown, reliable) == half);
  // An eye whose iris is seldom found while open (glare on glasses) is not shut by its
  // absence; the reliability is learnt from the open frames.
  const std::array<double, 2> unreliable{0, 0};
  CHECK(WithShutEyesClosed(half, none, layout, rest_openness, unreliable) == half);
  IrisReliability reliability;
  for (int t = 0; t < IrisReliability::kOpenFramesToJudge; ++t)
    reliability.Add(rest, right_seen, layout, rest_openness);
  CHECK(reliability.Of()[0] == 0);                     // never seen open
  CHECK(reliability.Of()[1] == 1);                     // seen in every open frame
  reliability.Add(half, none, layout, rest_openness);  // a closing frame does not count
  CHECK(reliability.Of()[1] == 1);
}

TEST_CASE("A closing upper lid closes as one: a point left on the lashes follows the other") {
  const FaceLayout layout = Ibug68Layout();
  const Points rest = Generated(0, 0).points;
  const std::array<double, 2> rest_openness{EyeOpenness(Eye(rest, 0)), EyeOpenness(Eye(rest, 1))};
  auto closing = [&](const Points& p, int e, int i) {
    const int upper = layout.upper_lids[e][i], lower = layout.lower_lids[e][i];
    return 1 - cv::norm(p[lower] - p[upper]) / cv::norm(rest[lower] - rest[upper]);
  };
  auto closed_by = [&](Points p, int e, std::array<double, 2> share) {
    for (int i = 0; i < 2; ++i) {
      const int upper = layout.upper_lids[e][i], lower = layout.lower_lids[e][i];
      p[upper] += share[i] * (rest[lower] - rest[upper]);
    }
    return p;
  };
  // As a tracker reads a blink: one point 0.8 closed, its neighbour still 0.1.
  const Points blink = closed_by(rest, 0, {0.8, 0.1});
  const Points together = WithLidsClosingTogether(blink, layout, rest_openness);
  CHECK(closing(together, 0, 0) == Approx(0.8).margin(0.01));
  CHECK(closing(together, 0, 1) == Approx(0.8).margin(0.03));
  // The other eye, open, is left as it reads, and so is an open eye whose lid takes the
  // gaze's shape (one point a little lower than the other) or a squint closing evenly.
  for (int k : layout.eyes[1]) CHECK(together[k] == blink[k]);
  const Points aside = closed_by(rest, 0, {0.2, -0.1});
  CHECK(WithLidsClosingTogether(aside, layout, rest_openness) == aside);
  const Points squint = closed_by(rest, 0, {0.5, 0.5});
  const Points squint_after = WithLidsClosingTogether(squint, layout, rest_openness);
  for (int k : layout.eyes[0]) CHECK(cv::norm(squint_after[k] - squint[k]) < 1e-6);
  // Between, as far as the most closed point reads: no switch.
  double last = 0.1;  // the second point's own closing
  for (double c = 0.2; c <= 0.9; c += 0.01) {
    const Points p = WithLidsClosingTogether(closed_by(rest, 0, {c, 0.1}), layout, rest_openness);
    const double now = closing(p, 0, 1);
    CHECK(now >= last - 1e-9);
    CHECK(now - last < 0.1);
    last = now;
  }
  const std::array<double, 2> unknown{NAN, NAN};
  CHECK(WithLidsClosingTogether(blink, layout, unknown) == blink);
}

}  // namespace retarget::testing
