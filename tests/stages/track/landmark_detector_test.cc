#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/error.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/helpers.h"

namespace retarget {

namespace {
// Mean point distance over the diagonal of the annotation's bounding box: the usual
// normalisation of 300-W style benchmarks when the box, not the eyes, is known.
double NormalisedError(const Points& got, const Points& truth) {
  std::vector<cv::Point2f> t(truth.begin(), truth.end());
  const cv::Rect box = cv::boundingRect(t);
  double sum = 0;
  for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(got[k] - truth[k]);
  return sum / static_cast<double>(truth.size()) / std::hypot(box.width, box.height);
}
}  // namespace

TEST_CASE("dlib's 68 points land on real annotated faces", "[track][landmarks]") {
  const LandmarkDetector68 detector;
  const std::string dir = testing::SharedDir() + "/data/faces/";
  for (const char* name : {"image_0010.png", "breakingbad.jpg", "takeo.ppm", "einstein.jpg"}) {
    INFO(name);
    const cv::Mat image = cv::imread(dir + name);
    REQUIRE_FALSE(image.empty());
    const std::string stem = std::string(name).substr(0, std::string(name).find('.'));
    const Points truth = ReadPts(dir + stem + ".pts", 1);
    const Points got = detector.DetectLargest(image);
    REQUIRE(got.size() == 68);
    CHECK(NormalisedError(got, truth) < 0.05);
  }
  CHECK_THROWS_WITH(detector.DetectLargest(cv::Mat(200, 200, CV_8UC3, cv::Scalar::all(90))),
                    "no face found");
  CHECK_THROWS_WITH(LandmarkDetector68("/nonexistent/model.dat"),
                    Catch::Contains("the 68-point landmark model is missing"));
}

}  // namespace retarget
