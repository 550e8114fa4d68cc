// The rig's geometry on synthetic rigid scenes with known answers.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "face/head_pose.h"
#include "stages/rig/factorization.h"
#include "stages/rig/pose_basis.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using testing::kExactPx;
using testing::MaxError;

namespace {

// A rigid face-like point cloud (mm, head frame), nose tips forward (negative z).
std::vector<cv::Point3d> Cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(70 * u(rng), 90 * u(rng), 30 * u(rng) - 10);
  return pts;
}

// Scaled orthographic projection at `angles`, `scale` px/mm, centred at `centre`.
Points Project(const std::vector<cv::Point3d>& cloud, const HeadAngles& angles, double scale,
               cv::Point2d centre) {
  return testing::ProjectFace(cloud, angles, scale, centre);
}

}  // namespace

TEST_CASE("Angle signs follow docs/conventions.md", "[rig][angles]") {
  const cv::Vec3d nose(0, 0, -50);  // nose tip of a frontal face
  const cv::Vec3d right_eye(30, -30, -20);
  const cv::Vec3d yawed = RotationFromAngles({20, 0, 0}) * nose;
  CHECK(yawed[0] > 10);  // positive yaw: nose toward image right
  const cv::Vec3d pitched = RotationFromAngles({0, 20, 0}) * nose;
  CHECK(pitched[1] < -10);  // positive pitch: nose toward image top (y down)
  const cv::Vec3d rolled = RotationFromAngles({0, 0, 20}) * right_eye;
  // Clockwise in an image with y down: the right eye (x > 0) moves down.
  CHECK(rolled[1] > right_eye[1] + 5);
  const HeadAngles back = AnglesFromRotation(RotationFromAngles({31, -12, 7}));
  CHECK(back.yaw_deg == Approx(31).margin(1e-9));
  CHECK(back.pitch_deg == Approx(-12).margin(1e-9));
  CHECK(back.roll_deg == Approx(7).margin(1e-9));
  CHECK(AngleBetween(RotationFromAngles({10, 0, 0}), RotationFromAngles({-20, 0, 0})) ==
        Approx(30).margin(1e-9));
}

TEST_CASE("Two views linearly combine into a third to within 0.05 px", "[rig][basis]") {
  const auto cloud = Cloud(68, 1);
  const Points left = Project(cloud, {-25, 5, 2}, 2.1, {300, 240});
  const Points right = Project(cloud, {20, -4, -3}, 1.9, {340, 250});
  const PoseBasis basis({left, right});
  CHECK(basis.conditioning() > 0.05);
  CHECK(basis.singular_values().size() == 4);
  CHECK(basis.singular_values()[3] < 1e-9 * basis.singular_values()[0]);  // rank 3: rigid
  for (const HeadAngles& a : {HeadAngles{0, 0, 0}, HeadAngles{35, 10, -5}, HeadAngles{-40, -15, 12},
                              HeadAngles{5, 25, 30}}) {
    INFO("yaw " << a.yaw_deg << " pitch " << a.pitch_deg << " roll " << a.roll_deg);
    const Points truth = Project(cloud, a, 2.4, {500, 120});
    SECTION("from every point") {
      CHECK(MaxError(basis.Synthesize(basis.Fit(truth)), truth) < kExactPx);
    }
    SECTION("from four representative points") {
      Points few(truth.size(), cv::Point2d(NAN, NAN));
      for (int k : {3, 17, 40, 61}) few[k] = truth[k];
      CHECK(MaxError(basis.Synthesize(basis.Fit(few)), truth) < kExactPx);
    }
  }
  CHECK(MaxError(basis.Synthesize(basis.PhotoCoefficients(0)), left) < 1e-9);
}

TEST_CASE("Fitting refuses too few or degenerate points", "[rig][basis]") {
  const auto cloud = Cloud(20, 2);
  const PoseBasis basis(
      {Project(cloud, {-20, 0, 0}, 2, {0, 0}), Project(cloud, {20, 0, 0}, 2, {0, 0})});
  Points three(20, cv::Point2d(NAN, NAN));
  for (int k : {1, 2, 3}) three[k] = {1.0 * k, 2.0 * k};
  CHECK_THROWS_WITH(basis.Fit(three), "3 known points; fitting a pose needs at least 4");
  CHECK_THROWS_WITH(basis.Fit(Points(5)), "5 points given where the rig has 20");
  // Two views of the same pose span only two directions: the basis says so.
  const Points same = Project(cloud, {10, 0, 0}, 2, {0, 0});
  const PoseBasis flat({same, same});
  CHECK(flat.conditioning() < 1e-9);
}

}  // namespace retarget

namespace retarget {

TEST_CASE("A camera fit weighs its points: weight 0 leaves a point out", "[rig][camera]") {
  const auto cloud = Cloud(20, 5);
  const Points exact = Project(cloud, {30, -10, 5}, 2, {320, 240});
  Points wild = exact;
  wild[3] += cv::Point2d(40, -25);  // a wild point
  std::vector<double> weights(cloud.size(), 1.0);
  weights[3] = 0;
  auto worst = [&](const OrthoCamera& camera) {
    double e = 0;
    for (size_t k = 0; k < cloud.size(); ++k)
      if (k != 3) e = std::max(e, cv::norm(camera.Project(cloud[k]) - exact[k]));
    return e;
  };
  CHECK(worst(FitOrthoCamera(cloud, wild, weights)) < kExactPx);
  const double equal = worst(FitOrthoCamera(cloud, wild));
  CHECK(equal > 1.0);
  // A small weight pulls less than a full one.
  weights[3] = 0.1;
  CHECK(worst(FitOrthoCamera(cloud, wild, weights)) < 0.3 * equal);
}

TEST_CASE("Factorization recovers relative rotations to within 0.5 degrees",
          "[rig][factorization]") {
  constexpr double kRotationTolDeg = 0.5;
  auto cloud = Cloud(12, 3);
  cloud[0] = {0, 0, -60};  // a nose tip: the point nearest the camera
  const std::vector<HeadAngles> poses = {{-5, 3, 1}, {-30, 0, 4}, {25, -8, -2}, {10, 20, 6}};
  std::vector<Points> photos;
  for (int i = 0; i < static_cast<int>(poses.size()); ++i)
    photos.push_back(Project(cloud, poses[i], 2.0 + 0.1 * i, {320.0 + 10 * i, 240.0}));
  const Factorization f = Factorize(photos, {0, 0});
  CHECK(f.determined);
  CHECK(f.residual_px < 1e-6);
  CHECK(f.shape[0].z < 0);
  const cv::Matx33d ref = RotationFromAngles(poses[0]);
  for (int i = 0; i < static_cast<int>(poses.size()); ++i) {
    INFO("photo " << i);
    const cv::Matx33d truth = RotationFromAngles(poses[i]) * ref.t();
    CHECK(AngleBetween(f.rotations[i], truth) < kRotationTolDeg);
    CHECK(f.scales[i] == Approx((2.0 + 0.1 * i) / 2.0).epsilon(1e-6));
  }
  // With pixel noise the answer degrades gracefully.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.3);
  for (auto& photo : photos)
    for (auto& p : photo) p += cv::Point2d(noise(rng), noise(rng));
  const Factorization noisy = Factorize(photos, {0, 0});
  for (size_t i = 0; i < poses.size(); ++i)
    CHECK(AngleBetween(noisy.rotations[i], RotationFromAngles(poses[i]) * ref.t()) < 3.0);
}

TEST_CASE("Two distinct poses do not determine the factorization, and it says so",
          "[rig][factorization]") {
  const auto cloud = Cloud(12, 4);
  const std::vector<Points> photos = {Project(cloud, {-20, 0, 0}, 2, {0, 0}),
                                      Project(cloud, {20, 0, 0}, 2, {0, 0}),
                                      Project(cloud, {20, 0, 0}, 2, {5, 5})};
  CHECK_FALSE(Factorize(photos).determined);
}

TEST_CASE("Two distinct poses and the depth ratio fix the cameras, the face bulging forward",
          "[rig][factorization]") {
  const auto cloud = Cloud(12, 4);
  FactorizationOptions options;
  options.assumed_depth_ratio = DepthRatio(cloud);  // its own, seen from between the photos
  for (const double half : {10.0, 20.0, 35.0}) {
    INFO("photos at yaw -" << half << " and +" << half);
    const std::vector<Points> photos = {Project(cloud, {-half, 0, 0}, 2, {0, 0}),
                                        Project(cloud, {half, 0, 0}, 2, {5, 5})};
    const Factorization f = Factorize(photos, options);
    CHECK_FALSE(f.determined);
    CHECK(f.depth_assumed);
    CHECK(f.residual_px < 1e-6);
    CHECK(AngleBetween(f.rotations[0], f.rotations[1]) == Approx(2 * half).margin(0.1));
  }
  // A deeper face than assumed: the angle between the photos comes out larger, and the
  // images are still reproduced exactly.
  options.assumed_depth_ratio *= 0.8;
  const std::vector<Points> photos = {Project(cloud, {-20, 0, 0}, 2, {0, 0}),
                                      Project(cloud, {20, 0, 0}, 2, {0, 0})};
  const Factorization f = Factorize(photos, options);
  CHECK(f.residual_px < 1e-6);
  CHECK(AngleBetween(f.rotations[0], f.rotations[1]) > 40.5);
}

TEST_CASE("Without a forward point, the face is taken to bulge toward the camera",
          "[rig][factorization]") {
  // A dome: the middle nearer the camera (smaller z) than the rim.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cv::Point3d> dome;
  for (int i = 0; i < 20; ++i) {
    const double x = 70 * u(rng), y = 90 * u(rng);
    dome.emplace_back(x, y, (x * x + y * y) / 250 - 30 + 3 * u(rng));
  }
  FactorizationOptions options;
  options.assumed_depth_ratio = 0.4;
  for (const double yaw : {15.0, 30.0}) {
    INFO("photos at yaw 0 and " << yaw);
    const std::vector<Points> photos = {Project(dome, {0, 0, 0}, 2, {0, 0}),
                                        Project(dome, {yaw, 0, 0}, 2, {0, 0})};
    const Factorization f = Factorize(photos, options);  // head frame = the first photo's
    double mz = 0, mt = 0;
    for (size_t k = 0; k < dome.size(); ++k) mz += f.shape[k].z, mt += dome[k].z;
    mz /= double(dome.size()), mt /= double(dome.size());
    double cov = 0;
    for (size_t k = 0; k < dome.size(); ++k) cov += (f.shape[k].z - mz) * (dome[k].z - mt);
    CHECK(cov > 0);  // not the depth mirror
  }
}

}  // namespace retarget
