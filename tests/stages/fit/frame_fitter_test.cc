// The per-frame fit on synthetic frames with known pose and expression.
#include <catch2/catch.hpp>

#include <algorithm>
#include <iterator>
#include <random>

#include "stages/fit/frame_fitter.h"
#include "stages/rig/mean_face.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

std::vector<cv::Point3d> Mix(const std::string& a, const std::string& b, double wb) {
  const auto fa = ExpressionFace(a), fb = ExpressionFace(b);
  std::vector<cv::Point3d> out;
  for (size_t k = 0; k < fa.size(); ++k) out.push_back((1 - wb) * fa[k] + wb * fb[k]);
  return out;
}

struct Fixture {
  TempDir dir;
  Rig rig;
  RigModel model;
  Fixture() {
    WriteSyntheticRig(dir.path() / "r", TwoPoseRig());
    rig = LoadRig((dir.path() / "r").string());
    model = PrepareRig(rig);
  }
};

FitOptions Unsmoothed(FitMode mode) {
  FitOptions o;
  o.mode = mode;
  o.pose_smoothing = 0;
  o.expression_smoothing = 0;
  return o;
}

}  // namespace

TEST_CASE("Self-reenactment from exact points: points and weights recovered", "[fit]") {
  Fixture f;
  FrameFitter fitter(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  for (const auto& [angles, smile] : std::vector<std::pair<HeadAngles, double>>{
           {{0, 0, 0}, 0.0}, {{25, 5, -3}, 0.7}, {{-30, -6, 8}, 0.3}, {{10, 10, 0}, 1.0}}) {
    INFO("yaw " << angles.yaw_deg << " smile " << smile);
    const Points truth = ProjectFace(Mix("neutral", "smile", smile), angles, 2.2, {640, 360});
    const FitResult r = fitter.Fit(truth);
    REQUIRE(r.ok);
    CHECK_FALSE(r.fell_back);
    // The weights lean toward neutral by about 1% (the ridge against noise); the points are
    // exact all the same, the motion beyond the rig carrying the rest.
    CHECK(r.weights[1] == Approx(smile).margin(0.02));
    CHECK(r.weights[0] + r.weights[1] == Approx(1.0));
    CHECK(MaxError(r.points, truth) < kExactPx);
    CHECK(r.residual_px < kExactPx);
  }
}

TEST_CASE("Noise and outliers give bounded errors", "[fit]") {
  Fixture f;
  FrameFitter fitter(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.5);
  const Points truth = ProjectFace(Mix("neutral", "smile", 0.5), {15, 0, 0}, 2.2, {640, 360});
  Points tracked = truth;
  for (auto& p : tracked) p += cv::Point2d(noise(rng), noise(rng));
  tracked[36] += cv::Point2d(40, -30);  // one wild rigid point (an eye corner)
  const FitResult r = fitter.Fit(tracked);
  REQUIRE(r.ok);
  double sum = 0;
  for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(r.points[k] - truth[k]);
  CHECK(sum / static_cast<double>(truth.size()) < 1.5);
  CHECK(r.weights[1] == Approx(0.5).margin(0.15));
}

TEST_CASE("Jaw points hidden behind a turned head's outline hardly move the fit", "[fit]") {
  // A tracker marks the outline there, out from where the jaw is: here 8 px out.
  Fixture f;
  const Points truth = ProjectFace(ExpressionFace("neutral"), {40, 0, 0}, 2.2, {640, 360});
  const PointTrust trust = PoseTrust(truth);
  REQUIRE_FALSE(trust.empty());
  Points tracked = truth;
  int hidden = 0;
  for (int k = 0; k <= 16; ++k)
    if (trust.hidden[k]) tracked[k].x += truth[k].x > truth[30].x ? 8 : -8, ++hidden;
  REQUIRE(hidden >= 1);
  auto error = [&](const FitResult& r) {
    REQUIRE(r.ok);
    double sum = 0;
    for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(r.points[k] - truth[k]);
    return sum / double(truth.size());
  };
  FrameFitter plain(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  FrameFitter weighed(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  const double unweighed = error(plain.Fit(tracked)),
               weighed_error = error(weighed.Fit(tracked, trust));
  INFO(hidden << " hidden; mean error " << unweighed << " px unweighed, " << weighed_error
              << " px weighed");
  CHECK(weighed_error < 0.5 * unweighed);
}

TEST_CASE("Relative mode moves the subject's face, not the performer's shape", "[fit]") {
  Fixture f;
  FrameFitter fitter(f.rig, f.model, Unsmoothed(FitMode::kRelative));
  // A performer with a wider face and a longer nose, neutral first, then smiling.
  auto performer = [](const std::string& expression) {
    auto face = ExpressionFace(expression);
    for (auto& p : face) p.x *= 1.15;
    for (int k = 27; k <= 35; ++k) face[k].y *= 1.1;
    return face;
  };
  const Points neutral = ProjectFace(performer("neutral"), {5, 0, 0}, 2.0, {640, 360});
  fitter.SetPerformerNeutral(PerformerRest(f.rig, f.model, {0}, {neutral}, 0));
  FitResult r = fitter.Fit(neutral);
  REQUIRE(r.ok);
  CHECK(r.weights[0] == Approx(1.0).margin(0.02));  // their neutral is our neutral
  const Points smiling = ProjectFace(performer("smile"), {5, 0, 0}, 2.0, {640, 360});
  r = fitter.Fit(smiling);
  // The identity bias (this wide face reads as 0.55 smile in the subject's basis) comes off;
  // the smile's amplitude is under-stated for a face this different (0.69 of 1.0), as the
  // performer's proportions scale their displacements against the subject's.
  CHECK(r.weights[1] > 0.6);
  CHECK(r.weights[1] < 1.2);
  // Absolute mode would take the performer's proportions as an expression instead.
  FrameFitter absolute(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  CHECK(std::abs(absolute.Fit(neutral).weights[1]) > std::abs(fitter.Fit(neutral).weights[1]));
}

TEST_CASE("A frame that cannot be fitted falls back to the last good one", "[fit][row13]") {
  Fixture f;
  FrameFitter fitter(f.rig, f.model, {});
  CHECK_FALSE(fitter.Fit(Points(68, cv::Point2d(NAN, NAN))).ok);  // nothing good yet
  const Points truth = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {640, 360});
  const FitResult good = fitter.Fit(truth);
  REQUIRE(good.ok);
  const FitResult bad = fitter.Fit(Points(68, cv::Point2d(NAN, NAN)));
  CHECK(bad.ok);
  CHECK(bad.fell_back);
  CHECK(MaxError(bad.points, good.points) < 1e-9);
  CHECK_FALSE(fitter.Fit(Points(12)).ok == false);  // wrong count: last good again
  // Shapes an affine camera could follow but no face makes: mirrored, flattened onto a
  // line, collapsed onto a point.
  Points mirrored = truth, line = truth, point = truth;
  for (auto& p : mirrored) p.x = 1280 - p.x;
  for (auto& p : line) p.y = 360;
  for (auto& p : point) p = truth[30];
  for (const Points* shape : {&mirrored, &line, &point}) {
    const FitResult r = fitter.Fit(*shape);
    CHECK(r.fell_back);
    CHECK(MaxError(r.points, good.points) < 1e-9);
  }
  CHECK_FALSE(fitter.Fit(truth).fell_back);
}

TEST_CASE("Pose smoothing holds a still head steady and follows a moving one", "[fit]") {
  Fixture f;
  FitOptions options = Unsmoothed(FitMode::kAbsolute);
  options.pose_smoothing = 2.0;
  // A step the size of a tracker's jitter is followed part of the way each frame, half way
  // within about lambda frames; a step the size of real motion almost at once.
  for (const double step : {1.0, 40.0}) {
    INFO("step " << step << " px");
    FrameFitter fitter(f.rig, f.model, options);
    const Points a = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {600, 360});
    const Points b = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {600 + step, 360});
    for (int i = 0; i < 5; ++i) fitter.Fit(a);
    std::vector<double> x;
    for (int i = 0; i < 12; ++i) x.push_back((fitter.Fit(b).points[30].x - a[30].x) / step);
    CHECK(x[11] == Approx(1.0).margin(0.03));
    if (step < 2) {
      CHECK(x[0] > 0.15);
      CHECK(x[0] < 0.5);
      int half = 0;
      while (half < 12 && x[half] < 0.5) ++half;
      CHECK(half <= 3);
    } else {
      CHECK(x[0] > 0.8);
    }
  }
}

}  // namespace retarget

#include <fstream>

#include "base/error.h"
#include "stages/fit/expression_track.h"

namespace retarget {

TEST_CASE("An expression track imposes interpolated weights over the fitted pose", "[fit]") {
  TempDir dir;
  std::ofstream(dir / "expr.yaml")
      << "keys: [{frame: 0, smile: 0.0}, {frame: 30, smile: 1.0}, {frame: 40, smile: 0.5}]\n";
  const ExpressionTrack track(dir / "expr.yaml", {"neutral", "smile"});
  CHECK(track.At(0)[0] == std::vector<double>{1.0, 0.0});
  CHECK(track.At(15)[0][1] == Approx(0.5));
  CHECK(track.At(15)[0][0] == Approx(0.5));
  CHECK(track.At(35)[0][1] == Approx(0.75));
  CHECK(track.At(100)[0][1] == Approx(0.5));  // held beyond the last key
  Fixture f;
  FrameFitter fitter(f.rig, f.model, Unsmoothed(FitMode::kAbsolute));
  const Points neutral = ProjectFace(ExpressionFace("neutral"), {12, 0, 0}, 2.0, {640, 360});
  const FitResult r = fitter.FitWithWeights(neutral, track.At(30));
  REQUIRE(r.ok);
  CHECK(r.weights[1] == Approx(1.0));
  // The pose is the neutral frame's; the expression is the imposed smile.
  const Points smile = ProjectFace(ExpressionFace("smile"), {12, 0, 0}, 2.0, {640, 360});
  CHECK(MaxError(r.points, smile) < 0.05);
  // Bad files name the file and key.
  std::ofstream(dir / "bad.yaml") << "keys: [{frame: 5, smiel: 1}]\n";
  CHECK_THROWS_WITH(
      ExpressionTrack(dir / "bad.yaml", {"neutral", "smile"}),
      Catch::Contains(
          "bad.yaml: line 1, column 8: keys[0]: 'smiel' is not an expression of the rig"));
  // An unknown key reads as in the configuration and rig.yaml: where, what, the nearest.
  std::ofstream(dir / "key.yaml") << "keys: [{frame: 1, smile: 1}]\nkey: 1\n";
  CHECK_THROWS_WITH(ExpressionTrack(dir / "key.yaml", {"neutral", "smile"}),
                    Catch::Contains("key.yaml: line 2, column 1: key: unknown key (did you mean "
                                    "'keys'?); known keys: keys"));
  std::ofstream(dir / "order.yaml") << "keys: [{frame: 5, smile: 1}, {frame: 5, smile: 0}]\n";
  CHECK_THROWS_WITH(ExpressionTrack(dir / "order.yaml", {"neutral", "smile"}),
                    Catch::Contains("keys must be in increasing frame order"));
}

TEST_CASE("An expression track keys the gaze between the keys that give one", "[fit]") {
  TempDir dir;
  std::ofstream(dir / "gaze.yaml") << "keys: [{frame: 0, smile: 0}, {frame: 10, gaze: [0.2, 0]},"
                                      " {frame: 20, smile: 1}, {frame: 30, gaze: [-0.1, 0.05]}]\n";
  const ExpressionTrack track(dir / "gaze.yaml", {"neutral", "smile"});
  CHECK(track.GazeAt(0)->x == Approx(0.2));  // before the first: held
  CHECK(track.GazeAt(20)->x == Approx(0.05));
  CHECK(track.GazeAt(20)->y == Approx(0.025));
  CHECK(track.GazeAt(99)->x == Approx(-0.1));
  std::ofstream(dir / "none.yaml") << "keys: [{frame: 0, smile: 0}]\n";
  CHECK_FALSE(ExpressionTrack(dir / "none.yaml", {"neutral", "smile"}).GazeAt(5));
  std::ofstream(dir / "bad.yaml") << "keys: [{frame: 0, gaze: [0.9, 0]}]\n";
  CHECK_THROWS_WITH(ExpressionTrack(dir / "bad.yaml", {"neutral", "smile"}),
                    Catch::Contains("keys[0].gaze[0]"));
  std::ofstream(dir / "form.yaml") << "keys: [{frame: 0, gaze: 0.1}]\n";
  CHECK_THROWS_WITH(ExpressionTrack(dir / "form.yaml", {"neutral", "smile"}),
                    Catch::Contains("expected [along, across]"));
}

}  // namespace retarget

namespace retarget {
namespace {

// The lids' mean distance (ibug68: 37-41, 38-40, 43-47, 44-46).
double LidsApart(const Points& p) {
  return (p[41].y - p[37].y + p[40].y - p[38].y + p[47].y - p[43].y + p[46].y - p[44].y) / 4;
}

}  // namespace

TEST_CASE("A blink as the tracker reads it shuts the subject's eyes, in its first frame", "[fit]") {
  Fixture f;
  FitOptions options = Unsmoothed(FitMode::kRelative);
  options.expression_smoothing = FitOptions{}.expression_smoothing;  // as a run has it
  FrameFitter fitter(f.rig, f.model, options);
  const Points neutral = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {640, 360});
  fitter.SetPerformerNeutral(PerformerRest(f.rig, f.model, {0}, {neutral}, 0));
  double open = 0;
  for (int i = 0; i < 3; ++i) open = LidsApart(fitter.Fit(neutral).points);
  REQUIRE(open > 5);
  // dlib's points on a shut eye: still about a third open.
  const Points shut = ProjectFace(Mix("neutral", "blink", 0.7), {0, 0, 0}, 2.0, {640, 360});
  CHECK(LidsApart(fitter.Fit(shut).points) < 0.15 * open);
  // Half closed (looking down) comes out about half closed, the lids never crossing.
  for (int i = 0; i < 3; ++i) fitter.Fit(neutral);
  const Points half = ProjectFace(Mix("neutral", "blink", 0.35), {0, 0, 0}, 2.0, {640, 360});
  double halfway = 0;
  for (int i = 0; i < 3; ++i) halfway = LidsApart(fitter.Fit(half).points);
  CHECK(halfway > 0.3 * open);
  CHECK(halfway < 0.7 * open);
  // Wider than rest: wider.
  const Points wide = ProjectFace(Mix("neutral", "blink", -0.3), {0, 0, 0}, 2.0, {640, 360});
  double wider = 0;
  for (int i = 0; i < 3; ++i) wider = LidsApart(fitter.Fit(wide).points);
  CHECK(wider > 1.15 * open);
}

TEST_CASE("Expression smoothing holds still lids steady and passes a blink", "[fit]") {
  Fixture f;
  FitOptions options = Unsmoothed(FitMode::kAbsolute);
  options.expression_smoothing = 2.0;
  FrameFitter fitter(f.rig, f.model, options);
  const Points neutral = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {640, 360});
  double open = 0;
  for (int i = 0; i < 3; ++i) open = LidsApart(fitter.Fit(neutral).points);
  // A tracker's flutter of the lids (a few hundredths of their opening) is damped...
  const Points flutter = ProjectFace(Mix("neutral", "blink", 0.04), {0, 0, 0}, 2.0, {640, 360});
  const double small = open - LidsApart(fitter.Fit(flutter).points);
  const double small_whole = open - LidsApart(flutter);
  CHECK(small < 0.6 * small_whole);
  // ... a blink passes in its first frame.
  for (int i = 0; i < 3; ++i) fitter.Fit(neutral);
  const Points blink = ProjectFace(Mix("neutral", "blink", 0.8), {0, 0, 0}, 2.0, {640, 360});
  const double closed = open - LidsApart(fitter.Fit(blink).points);
  CHECK(closed > 0.85 * (open - LidsApart(blink)));
}

}  // namespace retarget

namespace retarget {

TEST_CASE("A rig's shut-eyed photo gives the eyes their shape and texture when they shut",
          "[fit]") {
  TempDir dir;
  auto photos = TwoPoseRig();
  photos.push_back({"closed_left.png", "closed", {-20, 0, 0}});
  photos.push_back({"closed_right.png", "closed", {20, 0, 0}});
  // "closed" is ExpressionFace's blink under the rig's own name for it.
  for (auto& p : photos)
    if (p.expression == "closed") p.expression = "blink";
  WriteSyntheticRig(dir.path() / "r", photos);
  {  // the rig names the expression "closed"
    std::ifstream in(dir.path() / "r" / "rig.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (size_t at; (at = text.find("blink")) != std::string::npos;) text.replace(at, 5, "closed");
    std::ofstream(dir.path() / "r" / "rig.yaml") << text;
  }
  const Rig rig = LoadRig((dir.path() / "r").string());
  const RigModel model = PrepareRig(rig);
  const int closed = int(std::find(rig.expressions.begin(), rig.expressions.end(), "closed") -
                         rig.expressions.begin());
  REQUIRE(closed < int(rig.expressions.size()));
  const int eyes = LayoutOf(rig).region("eyes"), mouth = LayoutOf(rig).region("mouth");
  FrameFitter fitter(rig, model, Unsmoothed(FitMode::kRelative));
  const Points neutral = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {640, 360});
  fitter.SetPerformerNeutral(PerformerRest(rig, model, {0}, {neutral}, 0));
  fitter.Fit(neutral);
  const FitResult r =
      fitter.Fit(ProjectFace(Mix("neutral", "blink", 0.7), {0, 0, 0}, 2.0, {640, 360}));
  INFO("eyes' weight of the shut photo " << r.region_weights[eyes][closed]);
  CHECK(r.region_weights[eyes][closed] > 0.6);             // the eyes take it...
  CHECK(std::abs(r.region_weights[mouth][closed]) < 0.1);  // ... the mouth does not
  CHECK(LidsApart(r.points) < 0.2 * LidsApart(fitter.Fit(neutral).points));
}

}  // namespace retarget

namespace retarget {
using namespace testing;

TEST_CASE("Motion cut at its bound is said by region and direction; a full close is not cut",
          "[fit][warnings]") {
  Fixture f;
  FrameFitter fitter(f.rig, f.model, Unsmoothed(FitMode::kRelative));
  const Points neutral = ProjectFace(ExpressionFace("neutral"), {0, 0, 0}, 2.0, {640, 360});
  fitter.SetPerformerNeutral(PerformerRest(f.rig, f.model, {0}, {neutral}, 0));
  CHECK(fitter.Fit(neutral).cut_motion.empty());
  // The rig has no open mouth: a jaw dropped far past the bound on motion beyond the photos
  // (half the eyes' distance for the mouth).
  const Points gaping = ProjectFace(Mix("neutral", "open", 4.0), {0, 0, 0}, 2.0, {640, 360});
  const auto cut = fitter.Fit(gaping).cut_motion;
  for (const auto& c : cut) UNSCOPED_INFO("cut: " << c);
  CHECK(std::find(cut.begin(), cut.end(), "the mouth opens wider") != cut.end());
  CHECK(PhotoThatHelps("the mouth opens wider") == "a photo with the mouth open wide");
  // Brows raised far: the brows' direction.
  auto raised = ExpressionFace("neutral");
  for (int k = 17; k <= 26; ++k) raised[k].y -= 30;
  const auto brows = fitter.Fit(ProjectFace(raised, {0, 0, 0}, 2.0, {640, 360})).cut_motion;
  CHECK(std::find(brows.begin(), brows.end(), "the brows rise higher") != brows.end());
  // A blink shuts the eyes whole: nothing is lost to the bound, nothing said.
  const Points shut = ProjectFace(Mix("neutral", "blink", 1.0), {0, 0, 0}, 2.0, {640, 360});
  const auto blink = fitter.Fit(shut).cut_motion;
  CHECK(std::find(blink.begin(), blink.end(), "the lids close further") == blink.end());
}

}  // namespace retarget
