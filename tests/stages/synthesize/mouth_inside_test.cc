// The inside of an opening mouth glides from one photo's to another's and into the dark
// cavity: it never switches between two frames whose mouths open about as wide.
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// ibug68's inner lips.
std::vector<cv::Point> InnerLips(const Points& p) {
  std::vector<cv::Point> poly;
  for (int k = 60; k < 68; ++k) poly.emplace_back(cvRound(p[k].x), cvRound(p[k].y));
  return poly;
}

}  // namespace

TEST_CASE("An opening mouth's inside glides between photos and into the cavity",
          "[synthesize][mouth]") {
  TempDir dir;
  const std::vector<SyntheticPhoto> photos = {{"neutral_left.png", "neutral", {-20, 0, 0}},
                                              {"neutral_right.png", "neutral", {20, 0, 0}},
                                              {"open_left.png", "open", {-20, 0, 0}},
                                              {"open_right.png", "open", {20, 0, 0}}};
  const auto points = WriteSyntheticRig(dir.path() / "rig", photos);
  PaintSmoothFaces(dir.path() / "rig", photos, points);
  const Rig rig = LoadRig((dir.path() / "rig").string());
  const RigModel model = PrepareRig(rig);
  const FaceSynthesizer synthesizer(rig, model, {});
  const cv::Size canvas(480, 480);

  // The mouth opens in small steps from shut to past twice the photo's opening (where the
  // photo's inside would be stretched past use, and the cavity takes over).
  constexpr double kStep = 0.01;
  // A switch moved the inside's mean colour by 80-170 levels in one step; a glide over the
  // eased ranges moves it by a few.
  constexpr double kMaxChangePerStep = 10;
  cv::Mat previous;
  std::vector<cv::Point> previous_inside;
  double worst = 0, worst_at = 0, at_photo = -1, far_past = -1;
  for (double w = 0; w <= 3.0 + 1e-9; w += kStep) {
    const std::vector<double> weights{1 - w, w};
    const Points p = synthesizer.PointsAt({0, 0, 0}, weights, 2.4, {240, 250});
    const SynthesizedFace face =
        synthesizer.Render(UniformShape(p, weights), canvas, OrientHead(rig, model, p, weights));
    REQUIRE_FALSE(face.roi.empty());
    cv::Mat image(canvas, CV_8UC3, cv::Scalar::all(0));
    face.bgr.copyTo(image(face.roi), face.mask);
    // The inside, away from the lips' edges.
    cv::Mat inside = cv::Mat::zeros(canvas, CV_8U);
    cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{InnerLips(p)}, 255);
    cv::erode(inside, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
    if (cv::countNonZero(inside) >= 20) {
      const cv::Scalar mean = cv::mean(image, inside);
      const double brightness = (mean[0] + mean[1] + mean[2]) / 3;
      const long percent = std::lround(w * 100);
      if (percent == 100) at_photo = brightness;
      if (percent == 300) far_past = brightness;
      if (!previous.empty()) {
        const cv::Scalar before = cv::mean(previous, inside);
        const double change = (std::abs(mean[0] - before[0]) + std::abs(mean[1] - before[1]) +
                               std::abs(mean[2] - before[2])) /
                              3;
        if (change > worst) worst = change, worst_at = w;
      }
      previous = image;
    } else {
      previous.release();
    }
  }
  INFO("worst change " << worst << " at weight " << worst_at << "; the inside's brightness "
                       << at_photo << " as open as the photo, " << far_past << " three times");
  CHECK(worst <= kMaxChangePerStep);
  // Open as wide as the photo, the inside is the photo's teeth (about 220); three times as
  // wide, mostly the dark cavity (about 30).
  CHECK(at_photo >= 200);
  CHECK(far_past >= 0);
  CHECK(far_past <= 120);
}

}  // namespace retarget
