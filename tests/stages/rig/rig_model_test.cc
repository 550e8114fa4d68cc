// The prepared rig on synthetic rigs with known poses and shapes.
#include <catch2/catch.hpp>

#include <tuple>

#include "stages/rig/mean_face.h"
#include "stages/rig/rig_model.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/turning_head.h"

namespace retarget {
using namespace testing;

namespace {

constexpr double kAngleTolDeg = 0.5;  // exact points, orthographic: the bar

void CheckAngles(const HeadAngles& got, const HeadAngles& want, double tol) {
  CHECK(got.yaw_deg == Approx(want.yaw_deg).margin(tol));
  CHECK(got.pitch_deg == Approx(want.pitch_deg).margin(tol));
  CHECK(got.roll_deg == Approx(want.roll_deg).margin(tol));
}

}  // namespace

TEST_CASE("Three poses: factorization gives every photo's angles and the 3-D shape",
          "[rig][model]") {
  TempDir dir;
  const std::vector<SyntheticPhoto> photos = {{"n1.png", "neutral", {-25, 0, 3}},
                                              {"n2.png", "neutral", {5, 12, 0}},
                                              {"n3.png", "neutral", {28, -4, -2}},
                                              {"s1.png", "smile", {-20, 3, 0}},
                                              {"s2.png", "smile", {22, 0, 0}}};
  WriteSyntheticRig(dir.path() / "r", photos);
  const Rig rig = LoadRig((dir.path() / "r").string());
  const RigModel model = PrepareRig(rig);
  CHECK(model.orientation_source == OrientationSource::kFactorization);
  CHECK(model.warnings.empty());
  CHECK(model.reprojection_px < 0.01);
  for (size_t i = 0; i < photos.size(); ++i) {
    INFO("photo " << i);
    CheckAngles(model.angles[i], photos[i].pose, kAngleTolDeg);
    CHECK(model.cameras[i].scale == Approx(1.6).epsilon(1e-3));
  }
  const Similarity3 fit = AlignSimilarity(model.shapes[0], Ibug68MeanFace());
  CHECK(fit.residual < 0.01);
  CHECK(fit.scale == Approx(1).epsilon(1e-3));
}

TEST_CASE("Two poses: angles from the mean face, with a warning", "[rig][model]") {
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r", TwoPoseRig());
  const RigModel model = PrepareRig(LoadRig((dir.path() / "r").string()));
  CHECK(model.orientation_source == OrientationSource::kMeanFace);
  REQUIRE(model.warnings.size() == 1);
  CheckAngles(model.angles[0], {-20, 0, 0}, kAngleTolDeg);  // the subject is the mean face
  CheckAngles(model.angles[3], {20, 0, 0}, kAngleTolDeg);
}

TEST_CASE("Two poses of a custom scheme: a typical face's depth fixes the cameras, with a warning",
          "[rig][model]") {
  TempDir dir;
  const Rig rig = LoadRig(WriteTwoPhotoCustomRig(dir.path() / "r").string());
  REQUIRE(rig.scheme == PointScheme::kCustom);
  const RigModel model = PrepareRig(rig);
  CHECK(model.orientation_source == OrientationSource::kTwoViews);
  CHECK_FALSE(HasHeadAngles(model.orientation_source));
  REQUIRE(model.warnings.size() == 1);
  CHECK(model.warnings[0].find("third pose or control_points") != std::string::npos);
  CHECK(model.reprojection_px < 0.01);
  // The subject is the mean face, whose depth is the one assumed: the angles come out exact,
  // in the frame halfway between the photos.
  CheckAngles(model.angles[0], {-20, 0, 0}, kAngleTolDeg);
  CheckAngles(model.angles[1], {20, 0, 0}, kAngleTolDeg);
  CHECK(model.shapes[0][30].z < model.shapes[0][0].z);  // the nose in front of the jaw's end
  // A third view from nine marked points is the two photos' linear combination, exactly.
  const std::vector<int> marked = {36, 39, 42, 45, 31, 35, 48, 54, 8};
  for (const HeadAngles& a : {HeadAngles{0, 0, 0}, HeadAngles{12, 8, -5}, HeadAngles{-30, -6, 4}}) {
    INFO("yaw " << a.yaw_deg);
    const Points truth = ProjectFace(ExpressionFace("neutral"), a, 1.4, {200, 180});
    Points target(truth.size(), cv::Point2d(NAN, NAN));
    for (int k : marked) target[k] = truth[k];
    CHECK(MaxError(MixExpressions(model, FitPoses(model, target), {1.0}), truth) < kExactPx);
  }
}

TEST_CASE("A custom scheme's photos in one pose are refused, saying what to add", "[rig][model]") {
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r",
                    {{"n.png", "neutral", {10, 0, 0}}, {"s.png", "smile", {10, 0, 0}}},
                    "rigid_points: [27, 28, 29, 30, 31, 35, 36, 39, 42, 45]\n");
  MakeCustomScheme(dir.path() / "r");
  const Rig rig = LoadRig((dir.path() / "r").string());
  CHECK_THROWS_WITH(PrepareRig(rig), Catch::Contains("one pose only") &&
                                         Catch::Contains("add a photo of the head turned"));
}

TEST_CASE("Any pose and expression mix synthesizes to within 0.05 px", "[rig][model]") {
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r", TwoPoseRig());
  const RigModel model = PrepareRig(LoadRig((dir.path() / "r").string()));
  for (const HeadAngles& a :
       {HeadAngles{0, 0, 0}, HeadAngles{30, 8, -6}, HeadAngles{-30, -5, 10}}) {
    INFO("yaw " << a.yaw_deg);
    // Truth: the smile/neutral mix is linear in the 3-D points.
    const auto neutral = ExpressionFace("neutral"), smile = ExpressionFace("smile");
    std::vector<cv::Point3d> mixed;
    for (size_t k = 0; k < neutral.size(); ++k) mixed.push_back(0.3 * neutral[k] + 0.7 * smile[k]);
    const Points truth = ProjectFace(mixed, a, 2.0, {400, 300});
    // From the reference's points (all of them, as a tracker would give).
    const Points n_truth = ProjectFace(neutral, a, 2.0, {400, 300});
    const Points s_truth = ProjectFace(smile, a, 2.0, {400, 300});
    std::vector<PoseCoefficients> poses = {model.bases[0].Fit(n_truth),
                                           model.bases[1].Fit(s_truth)};
    CHECK(MaxError(MixExpressions(model, poses, {0.3, 0.7}), truth) < kExactPx);
    // From the control points rotated to the angles ("directly specifying the orientation").
    const Points control = ControlPointsAt(model, 68, a, 2.0, {400, 300});
    const auto by_angles = FitPoses(model, control);
    CHECK(MaxError(MixExpressions(model, by_angles, {0.3, 0.7}), truth) < kExactPx);
  }
}

TEST_CASE("One portrait is a rig: its camera and depth from the mean face, any pose from it",
          "[rig][model][one-photo]") {
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r", {{"front.png", "neutral", {0, 0, 0}}});
  const Rig rig = LoadRig((dir.path() / "r").string());
  REQUIRE(rig.notes.size() == 1);
  CHECK(rig.notes[0].rfind("one photo:", 0) == 0);
  CHECK(rig.warnings.empty());  // a note of what it is, not a fault
  const RigModel model = PrepareRig(rig);
  CHECK(model.orientation_source == OrientationSource::kMeanFace);
  CheckAngles(model.angles[0], {0, 0, 0}, kAngleTolDeg);
  // The subject is the mean face, whose depth the portrait takes: every pose is exact.
  for (const HeadAngles& a :
       {HeadAngles{25, 0, 0}, HeadAngles{-30, 10, 5}, HeadAngles{0, -15, 0}}) {
    INFO("yaw " << a.yaw_deg << " pitch " << a.pitch_deg);
    const Points control = ControlPointsAt(model, 68, a, 1.6, {160, 160});
    const Points drawn = model.bases[0].Synthesize(model.bases[0].Fit(control));
    CHECK(MaxError(drawn, ProjectFace(ExpressionFace("neutral"), a, 1.6, {160, 160})) < kExactPx);
  }
}

TEST_CASE("Photos all in one pose get their other views turned from the shape",
          "[rig][model][one-photo]") {
  // The paper's smallest rig taken from the front: a neutral and a smiling photo, both
  // frontal. Neither expression has a second pose among the photos.
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r",
                    {{"n.png", "neutral", {0, 0, 0}}, {"s.png", "smile", {0, 0, 0}}});
  const RigModel model = PrepareRig(LoadRig((dir.path() / "r").string()));
  const Points control = ControlPointsAt(model, 68, {25, 0, 0}, 1.6, {160, 160});
  const Points neutral = model.bases[0].Synthesize(model.bases[0].Fit(control));
  CHECK(MaxError(neutral, ProjectFace(ExpressionFace("neutral"), {25, 0, 0}, 1.6, {160, 160})) <
        kExactPx);
  // The smile's depth change (mouth corners 2 mm forward) is what one pose cannot show.
  const Points smile = model.bases[1].Synthesize(model.bases[1].Fit(control));
  CHECK(MaxError(smile, ProjectFace(ExpressionFace("smile"), {25, 0, 0}, 1.6, {160, 160})) <
        1.6 * 2.0 * std::sin(25 * M_PI / 180) + kExactPx);
}

TEST_CASE("Photos a few degrees apart take their depth from the mean face, not from noise",
          "[rig][model]") {
  // Three neutral photos 3 degrees apart with a tracker's noise on their points: their rays
  // meet at a glancing angle, and triangulating them turned a pixel's noise into a depth error
  // tens of times larger (the face drawn at another pose came apart).
  TempDir dir;
  const auto written = WriteSyntheticRig(dir.path() / "r", {{"a.png", "neutral", {-3, 0, 0}},
                                                            {"b.png", "neutral", {0, 0, 0}},
                                                            {"c.png", "neutral", {3, 0, 0}}});
  cv::RNG rng(7);
  for (size_t i = 0; i < written.size(); ++i) {
    Points noisy = written[i];
    for (auto& p : noisy) p += cv::Point2d(rng.gaussian(0.5), rng.gaussian(0.5));
    WritePts((dir.path() / "r" / std::string(1, char('a' + i))).string() + ".pts", noisy, 0);
  }
  const RigModel model = PrepareRig(LoadRig((dir.path() / "r").string()));
  CHECK(model.depth_from_mean_face);
  bool said = false;
  for (const auto& w : model.warnings) said |= w.find("nearly one pose") != std::string::npos;
  CHECK(said);
  // The synthetic face is the mean face: at yaw 25 it is drawn within a twentieth of its width
  // (about 220 px here; the depth triangulated from the rays put points 167 px off).
  const Points control = ControlPointsAt(model, 68, {25, 0, 0}, 1.6, {160, 160});
  const Points drawn = model.bases[0].Synthesize(model.bases[0].Fit(control));
  CHECK(MaxError(drawn, ProjectFace(ExpressionFace("neutral"), {25, 0, 0}, 1.6, {160, 160})) <
        11.0);
}

TEST_CASE("A one-photo expression is carried to other poses through the 3-D shape",
          "[rig][model]") {
  TempDir dir;
  WriteSyntheticRig(dir.path() / "r", {{"n1.png", "neutral", {-20, 0, 0}},
                                       {"n2.png", "neutral", {20, 0, 0}},
                                       {"b.png", "brows", {-20, 0, 0}},
                                       {"s.png", "smile", {-20, 0, 0}}});
  const RigModel model = PrepareRig(LoadRig((dir.path() / "r").string()));
  const Points control = ControlPointsAt(model, 68, {25, 0, 0}, 1.6, {160, 160});
  // Brows up move in the face's plane: derived views are exact.
  const Points brows = model.bases[1].Synthesize(model.bases[1].Fit(control));
  CHECK(MaxError(brows, ProjectFace(ExpressionFace("brows"), {25, 0, 0}, 1.6, {160, 160})) <
        kExactPx);
  // One photo cannot show how an expression changes depth (the smile brings the mouth
  // corners 2 mm forward): the derived views keep the neutral depth, off by what that
  // depth shows between the photo's yaw and the requested one.
  const Points smile = model.bases[2].Synthesize(model.bases[2].Fit(control));
  const double unseen_px = 1.6 * 2.0 * (std::sin(25 * M_PI / 180) + std::sin(20 * M_PI / 180));
  CHECK(MaxError(smile, ProjectFace(ExpressionFace("smile"), {25, 0, 0}, 1.6, {160, 160})) <
        unseen_px);
}

}  // namespace retarget

namespace retarget {

TEST_CASE("The mean face's jaw turns behind the outline on the far side of a turned head",
          "[rig][mean_face]") {
  // Frontal: every jaw point faces the camera (the ends least, about half).
  for (double f : FacingCamera(cv::Matx33d::eye())) CHECK(f > 0.4);
  // Turned 60 degrees: one side's end points go behind, the other's face the camera more,
  // the chin still faces it.
  const auto turned = FacingCamera(RotationFromAngles({60, 0, 0}));
  const bool left_away = turned[0] < 0;
  CHECK(turned[left_away ? 16 : 0] > 0.5);
  CHECK(turned[left_away ? 0 : 16] < -0.2);
  CHECK(turned[8] > 0.3);
  for (size_t k = 17; k < turned.size(); ++k) CHECK(turned[k] == 1.0);
}

TEST_CASE("The trust in points follows the pose: hidden jaw points weigh little",
          "[rig][mean_face]") {
  // The mean face itself seen at a pose (scaled orthographic, 2 px per mm).
  auto seen = [](const HeadAngles& angles) {
    const cv::Matx33d r = RotationFromAngles(angles);
    Points points;
    for (const auto& p : Ibug68MeanFace()) {
      const cv::Vec3d c = r * cv::Vec3d(p.x, p.y, p.z);
      points.emplace_back(300 + 2 * c[0], 300 + 2 * c[1]);
    }
    return points;
  };
  const PointTrust frontal = PoseTrust(seen({0, 0, 0}));
  REQUIRE(frontal.confidence.size() == 68);
  for (size_t k = 0; k < 68; ++k) {
    CHECK_FALSE(frontal.hidden[k]);
    CHECK(frontal.confidence[k] == Approx(1.0));
  }
  const PointTrust turned = PoseTrust(seen({50, 0, 0}));
  int hidden = 0, left = 0;
  for (size_t k = 0; k < 68; ++k) {
    hidden += turned.hidden[k];
    left += turned.hidden[k] && k < 8;
    // A hidden point at a tenth; the inner points fully trusted.
    if (turned.hidden[k]) CHECK(turned.confidence[k] == Approx(0.1));
    if (k >= 17) CHECK(turned.confidence[k] == Approx(1.0));
  }
  // The far side's, from its end toward the chin (at 50 degrees, 7 of them).
  CHECK(hidden >= 2);
  CHECK((left == 0 || left == hidden));
  CHECK_FALSE(turned.hidden[8]);
  // No camera fits too few points: no trust.
  CHECK(PoseTrust(Points(68, cv::Point2d(NAN, NAN))).empty());
}

TEST_CASE("The head's angles read through the mean face follow the turn, not the outline",
          "[rig][mean_face]") {
  // The generated head's true points, its jaw marked along the face's outline as annotators
  // and the predictor mark it. A fit to all 68 points let the outline pull it toward the
  // front: a yaw of 45 degrees read as 16, 65 as 32, a pitch of 20 as 6.
  constexpr double kToleranceDeg = 3;  // the generated head is not the mean face
  for (const auto& [spec, yaw, pitch] : {std::tuple<const char*, double, double>{"yaw=30", 30, 0},
                                         {"yaw=-45", -45, 0},
                                         {"yaw=65", 65, 0},
                                         {"pitch=20", 0, 20},
                                         {"pitch=-30", 0, -30}}) {
    const TurningHead head(spec, 20000, false, true);  // held at the angle
    Points truth;
    head.Frame(0, &truth);
    const auto angles = MeanFaceAngles(truth);
    INFO(spec);
    REQUIRE(angles);
    CHECK(angles->yaw_deg == Approx(yaw).margin(kToleranceDeg));
    CHECK(angles->pitch_deg == Approx(pitch).margin(kToleranceDeg));
  }
}

}  // namespace retarget
