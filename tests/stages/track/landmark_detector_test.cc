#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/test_photos.h"

namespace retarget {

using testing::NormalisedPointError;

TEST_CASE("dlib's 68 points land on real annotated faces", "[track][landmarks]") {
  const LandmarkDetector68 detector;
  // The shipped photo's points are dlib's own (checked by hand): only the research photos'
  // independent annotations measure the model.
  for (const std::string& name : testing::RealPhotos()) {
    if (name == testing::kShippedPhoto) continue;
    INFO(name);
    const testing::TestPhoto photo = testing::LoadTestPhoto(name);
    const Points& truth = photo.points;
    const Points got = detector.DetectLargest(photo.image);
    REQUIRE(got.size() == 68);
    CHECK(NormalisedPointError(got, truth) < 0.05);
  }
  CHECK_THROWS_WITH(detector.DetectLargest(cv::Mat(200, 200, CV_8UC3, cv::Scalar::all(90))),
                    "no face found");
  CHECK_THROWS_WITH(LandmarkDetector68("/nonexistent/model.dat"),
                    Catch::Contains("the 68-point landmark model is missing"));
}

}  // namespace retarget
