#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/helpers.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/test_photos.h"
#include "tests/testing/turning_head.h"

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

TEST_CASE("A photo of a face turned past the frontal detector's reach gets its 68 points",
          "[track][landmarks]") {
  // `rig landmarks` on a three-quarter or profile photo: dlib's detector finds no face there;
  // the CNN's five points pose the mean face the cascade starts from (before: "no face
  // found"). Errors over the true box's diagonal: 0.073 and 0.066 at yaw 60 and -60; seeded
  // the same way from the true points, the predictor itself is 0.075-0.08 off at 55 degrees
  // (face_tracker.cc).
  const LandmarkDetector68 detector;
  for (const char* spec : {"yaw=60", "yaw=-60"}) {
    INFO(spec);
    const testing::TurningHead head(spec, 40, false, true);  // at its angle from frame 0
    Points truth;
    const cv::Mat photo = head.Frame(0, &truth);
    REQUIRE(detector.DetectFaces(photo, 800, LandmarkDetector68::Effort::kHarder).empty());
    const Points got = detector.DetectLargest(photo);
    REQUIRE(got.size() == 68);
    CHECK(NormalisedPointError(got, truth) < 0.1);
  }
}

TEST_CASE("A real video frame of a turned head, which dlib finds no face in, gets its 68 points",
          "[track][landmarks]") {
  // 300-VW 401: a bowed, turned, backlit head (0.077 of the true box's diagonal off).
  SKIP_WITHOUT_RESEARCH_FACES();
  const LandmarkDetector68 detector;
  const std::string base = testing::ResearchFacesDir() + "/300vw/401";
  const cv::Mat frame = cv::imread(base + "/imgs/000731.jpg");
  REQUIRE(detector.DetectFaces(frame, 800, LandmarkDetector68::Effort::kHarder).empty());
  const Points got = detector.DetectLargest(frame);
  CHECK(NormalisedPointError(got, ReadPts(base + "/annot/000731.pts", 1)) < 0.1);
}

}  // namespace retarget
