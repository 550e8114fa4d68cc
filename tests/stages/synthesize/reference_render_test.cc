// Small reference renders kept in tests/data/render: a synthetic rig (mean face, smooth
// procedural texture, two poses of neutral and smile) rendered at three poses and an
// expression mix must keep looking the same. RETARGET_UPDATE_REFERENCES=1 rewrites them
// (look at them before committing).
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>

#include "stages/orient/head_orientation.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

constexpr double kMinPsnrDb = 40.0;  // allows arithmetic differences, not visible changes

// Rewrites each rig photo with a smooth texture that varies with the face: bands and
// gradients fixed to the points, so a wrong warp or blend shows.
void Texture(const fs::path& rig, const std::vector<SyntheticPhoto>& photos,
             const std::vector<Points>& points) {
  for (size_t i = 0; i < photos.size(); ++i) {
    cv::Mat image(320, 320, CV_8UC3);
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x)
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(80 + y / 4), uchar(120 + x / 5), 150);
    const Points& p = points[i];
    const bool smile = photos[i].expression == "smile";
    cv::ellipse(image, cv::RotatedRect(p[30], cv::Size2f(60, 80), 0), {90, 140, 220}, -1,
                cv::LINE_AA);
    for (int eye : {36, 42})
      cv::circle(image, (p[eye] + p[eye + 3]) * 0.5, 7, {60, 40, 30}, -1, cv::LINE_AA);
    cv::line(image, p[48], p[54], smile ? cv::Scalar(40, 40, 200) : cv::Scalar(70, 70, 160), 4,
             cv::LINE_AA);
    cv::GaussianBlur(image, image, {0, 0}, 1.5);
    cv::imwrite((rig / photos[i].file).string(), image);
  }
}

double Psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

}  // namespace

TEST_CASE("Reference renders keep looking the same", "[synthesize][reference]") {
  TempDir dir;
  const auto photos = TwoPoseRig();
  const auto points = WriteSyntheticRig(dir.path() / "rig", photos);
  Texture(dir.path() / "rig", photos, points);
  const Rig rig = LoadRig((dir.path() / "rig").string());
  const RigModel model = PrepareRig(rig);
  const FaceSynthesizer synthesizer(rig, model, {});
  const fs::path refs = fs::path(SourceDir()) / "tests/data/render";
  const bool update = std::getenv("RETARGET_UPDATE_REFERENCES") != nullptr;
  struct Case {
    std::string name;
    HeadAngles angles;
    std::vector<double> weights;
  };
  for (const Case& c :
       {Case{"neutral_yaw-30", {-30, 0, 0}, {1, 0}}, Case{"neutral_yaw0", {0, 0, 0}, {1, 0}},
        Case{"smile_yaw30", {30, 5, 0}, {0, 1}}, Case{"mix_yaw10", {10, -5, 8}, {0.5, 0.5}}}) {
    INFO(c.name);
    const cv::Size canvas(160, 160);
    Points p = synthesizer.PointsAt(c.angles, c.weights, 0.8, {80, 84});
    const SynthesizedFace face = synthesizer.Render(UniformShape(p, c.weights), canvas,
                                                    OrientHead(rig, model, p, c.weights));
    cv::Mat image(canvas, CV_8UC3, cv::Scalar::all(255));
    face.bgr.copyTo(image(face.roi), face.mask);
    const std::string path = (refs / (c.name + ".png")).string();
    if (update) {
      cv::imwrite(path, image);
      continue;
    }
    const cv::Mat reference = cv::imread(path);
    INFO("missing reference " << path << ": run with RETARGET_UPDATE_REFERENCES=1");
    REQUIRE_FALSE(reference.empty());
    CHECK(Psnr(image, reference) > kMinPsnrDb);
  }
}

}  // namespace retarget
