// A photo added to a one-portrait rig takes over where it covers, and gradually: as the head
// turns toward its pose, or the face moves into its expression, the drawn face glides into
// it; and where it does not cover, the face stays as the portrait alone drew it.
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <functional>

#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// The added photos are tinted so that what comes from them shows (real photos differ in
// light as much).
const cv::Scalar kAddedTint(-25, 15, 30);
const cv::Size kCanvas(400, 400);

struct Subject {
  Subject(const std::vector<SyntheticPhoto>& photos, int max_sources = 4) {
    const auto points = WriteSyntheticRig(dir.path() / "rig", photos);
    std::vector<cv::Scalar> tints(photos.size(), kAddedTint);
    tints[0] = cv::Scalar::all(0);  // the portrait
    PaintSmoothFaces(dir.path() / "rig", photos, points, tints);
    rig = LoadRig((dir.path() / "rig").string());
    model = PrepareRig(rig);
    SynthesizeOptions options;
    options.max_sources = max_sources;
    synthesizer = std::make_unique<FaceSynthesizer>(rig, model, options);
  }
  // The face drawn at `angles` with expression weights `weights` (the portrait's expression
  // first), on black.
  cv::Mat Draw(const HeadAngles& angles, const std::vector<double>& weights) const {
    const Points p = synthesizer->PointsAt(angles, weights, 2.0, {200, 210});
    const SynthesizedFace face =
        synthesizer->Render(UniformShape(p, weights), kCanvas, OrientHead(rig, model, p, weights));
    cv::Mat image(kCanvas, CV_8UC3, cv::Scalar::all(0));
    if (!face.roi.empty()) face.bgr.copyTo(image(face.roi), face.mask);
    return image;
  }
  TempDir dir;
  Rig rig;
  RigModel model;
  std::unique_ptr<FaceSynthesizer> synthesizer;
};

// Mean absolute difference over the pixels both images' faces cover.
double FaceDifference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat grey_a, grey_b, both;
  cv::cvtColor(a, grey_a, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b, grey_b, cv::COLOR_BGR2GRAY);
  cv::bitwise_and(grey_a > 0, grey_b > 0, both);
  cv::erode(both, both, cv::Mat());
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff, both);
  return (m[0] + m[1] + m[2]) / 3;
}

// Over a sweep of `steps` + 1 small moves (`at(i)` the face's pose and expression), the
// largest change between two neighbouring faces over the median change.
double WorstStepOverMedian(const Subject& s,
                           const std::function<std::pair<HeadAngles, std::vector<double>>(int)>& at,
                           int steps) {
  std::vector<double> changes;
  cv::Mat before;
  for (int i = 0; i <= steps; ++i) {
    const auto [angles, weights] = at(i);
    const cv::Mat now = s.Draw(angles, weights);
    if (!before.empty()) changes.push_back(FaceDifference(before, now));
    before = now;
  }
  std::vector<double> sorted = changes;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = std::max(1e-3, sorted[sorted.size() / 2]);
  return *std::max_element(changes.begin(), changes.end()) / median;
}

// composite_bench counts a pop at 3 times the median change; a glide stays well under.
constexpr double kSpike = 3;

}  // namespace

TEST_CASE("A photo added to a portrait takes over its pose gradually, and nothing else",
          "[synthesize][one-photo]") {
  const std::vector<SyntheticPhoto> photos = {{"front.png", "neutral", {0, 0, 0}},
                                              {"turned.png", "neutral", {30, 0, 0}}};
  const Subject portrait({photos[0]});
  const Subject added(photos);
  // The head turns from the portrait's pose past the added photo's, half a degree a frame.
  const auto turning = [](int i) {
    return std::pair<HeadAngles, std::vector<double>>{{0.5 * i, 0, 0}, {1.0}};
  };
  const double added_steps = WorstStepOverMedian(added, turning, 80);
  INFO("the largest step over the median, turning: " << added_steps);
  CHECK(added_steps < kSpike);
  // The measure sees a switch: the same rig drawing from its one nearest photo jumps where
  // the nearest changes.
  const Subject nearest_only(photos, 1);
  CHECK(WorstStepOverMedian(nearest_only, turning, 80) > 2 * kSpike);
  // At the portrait's pose, the added photo changes next to nothing (its weight there is
  // under 1%); at its own pose, it is what is drawn (its tint shows).
  CHECK(FaceDifference(portrait.Draw({0, 0, 0}, {1.0}), added.Draw({0, 0, 0}, {1.0})) < 1.5);
  const cv::Mat own = added.Draw({30, 0, 0}, {1.0});
  CHECK(FaceDifference(portrait.Draw({30, 0, 0}, {1.0}), own) > 15);
}

TEST_CASE("A smile added to a portrait takes over as the face smiles, gradually",
          "[synthesize][one-photo]") {
  const std::vector<SyntheticPhoto> photos = {{"front.png", "neutral", {0, 0, 0}},
                                              {"smile.png", "smile", {0, 0, 0}}};
  const Subject portrait({photos[0]});
  const Subject added(photos);
  for (double yaw : {0.0, 20.0}) {
    INFO("yaw " << yaw);
    // The smile comes in a fiftieth at a time.
    const auto smiling = [yaw](int i) {
      const double w = i / 50.0;
      return std::pair<HeadAngles, std::vector<double>>{{yaw, 0, 0}, {1 - w, w}};
    };
    const double steps = WorstStepOverMedian(added, smiling, 50);
    INFO("the largest step over the median, smiling: " << steps);
    CHECK(steps < kSpike);
  }
  // At rest, the smile's photo is not drawn from at all.
  CHECK(FaceDifference(portrait.Draw({0, 0, 0}, {1.0}), added.Draw({0, 0, 0}, {1.0, 0.0})) < 1.5);
}

}  // namespace retarget
