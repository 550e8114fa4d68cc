// The performer's rest found online (fit.rest: online) against the whole clip's, on exact
// points of a performer who turns, smiles, opens the mouth, raises the brows and blinks.
#include <catch2/catch.hpp>

#include <cmath>

#include "stages/fit/frame_fitter.h"
#include "stages/fit/online_rest.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// How close the online rest comes to the whole clip's once calibrated, in the performer's
// eye distances (the clip's rest itself moves by about this much between halves of a clip).
constexpr double kNearClipRest = 0.01;
// The most the rest may move between two frames after the first: no jump in the output.
constexpr double kMaxStep = 0.004;

// A performer unlike the subject (wider, a longer nose) doing `expression`.
std::vector<cv::Point3d> Performer(const std::string& expression) {
  auto face = ExpressionFace(expression);
  for (auto& p : face) p.x *= 1.12;
  for (int k = 27; k <= 35; ++k) face[k].y *= 1.08;
  return face;
}

// Frame t: smiling for its first 20 frames (a rest that starts wrong), then at rest but for
// a smile, an open mouth, raised brows and blinks now and then, the head turning slowly.
Points PerformerFrame(int t) {
  std::string expression = "neutral";
  if (t < 20 || (t % 90 >= 40 && t % 90 < 52))
    expression = "smile";
  else if (t % 70 >= 30 && t % 70 < 36)
    expression = "open";
  else if (t % 110 >= 60 && t % 110 < 70)
    expression = "brows";
  else if (t % 45 == 7 || t % 45 == 8)
    expression = "blink";
  const HeadAngles pose{25 * std::sin(t / 40.0), 8 * std::sin(t / 27.0), 4 * std::sin(t / 33.0)};
  return ProjectFace(Performer(expression), pose, 2.0, {640, 360});
}

double RestDistance(const PerformerNeutral& a, const PerformerNeutral& b, const FaceLayout& l) {
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < a.shape.size(); ++k)
    if (IsKnown(a.shape[k]) && IsKnown(b.shape[k])) sum += cv::norm(a.shape[k] - b.shape[k]), ++n;
  return n ? sum / n / EyeDistance(b.shape, l) : INFINITY;
}

}  // namespace

TEST_CASE("The online rest comes to the whole clip's, without jumps", "[fit][online]") {
  TwoPoseSubject f;
  const FaceLayout layout = LayoutOf(f.rig);
  const int frames = 600;
  std::vector<int64_t> numbers;
  std::vector<Points> images;
  for (int t = 0; t < frames; ++t) numbers.push_back(t), images.push_back(PerformerFrame(t));
  const PerformerNeutral clip = PerformerRest(f.rig, f.model, numbers, images, std::nullopt);
  REQUIRE_FALSE(clip.empty());

  OnlineRest online = OnlineRestFor(f.rig, f.model);
  online.SetFrameRate(30);
  PerformerNeutral before;
  double largest_step = 0, at_first_second = 0;
  for (int t = 0; t < frames; ++t) {
    online.Add(t, images[t]);
    REQUIRE_FALSE(online.rest().empty());
    if (!before.empty())
      largest_step = std::max(largest_step, RestDistance(online.rest(), before, layout));
    before = online.rest();
    if (t == 29) at_first_second = RestDistance(online.rest(), clip, layout);
  }
  const double at_end = RestDistance(online.rest(), clip, layout);
  INFO("from the clip's rest: " << at_first_second << " after a second (the performer smiled "
                                << "through its first 20 frames), " << at_end << " at the end; "
                                << "largest step " << largest_step << " eye distances");
  CHECK(online.calibrated());
  CHECK(at_end < kNearClipRest);
  CHECK(largest_step < kMaxStep);
  // What the first frames start from (a smile) is not kept.
  const PerformerNeutral smile = PerformerRest(f.rig, f.model, {0}, {images[0]}, std::nullopt);
  CHECK(RestDistance(smile, clip, layout) > 3 * at_end);
}

TEST_CASE("The online rest keeps a bounded sample of the whole past", "[fit][online]") {
  TwoPoseSubject f;
  OnlineRestOptions options;
  options.sample_frames = 40;
  OnlineRest online(f.model.shapes[0], f.rig.rigid_points, LayoutOf(f.rig), options);
  for (int t = 0; t < 1000; ++t) {
    online.Add(t, PerformerFrame(t));
    REQUIRE(online.sample_size() < options.sample_frames);
  }
  CHECK(online.frames_seen() == 1000);
  // Spread over the whole past: the earliest frame kept is the first.
  CHECK(online.sample_frames().front() == 0);
  CHECK(online.sample_frames().back() > 900);
}

TEST_CASE("A rest eased toward another moves by the share asked", "[fit][online]") {
  PerformerNeutral from, to;
  from.shape = {{0, 0}, {NAN, NAN}, {2, 2}};
  to.shape = {{10, 0}, {5, 5}, {2, 2}};
  from.shape3d = {{0, 0, 0}, {0, 0, 0}, {2, 2, 2}};
  to.shape3d = {{10, 0, 4}, {5, 5, 5}, {2, 2, 2}};
  to.frames = 7;
  const PerformerNeutral mid = EaseRest(from, to, 0.25);
  CHECK(mid.shape[0].x == Approx(2.5));
  CHECK(mid.shape[1].x == Approx(5));  // unknown before: taken as it is
  CHECK(mid.shape[2].x == Approx(2));
  CHECK(mid.shape3d[0].z == Approx(1));
  CHECK(mid.frames == 7);
}

}  // namespace retarget
