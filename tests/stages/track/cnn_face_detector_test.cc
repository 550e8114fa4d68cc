// YuNet through OpenCV's DNN: faces found on real photos and on heads turned past dlib's
// reach, boxes on the faces, the five points on the features.
#include "stages/track/cnn_face_detector.h"

#include <catch2/catch.hpp>

#include "base/error.h"
#include "face/face_layout.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/test_photos.h"
#include "tests/testing/turning_head.h"

namespace retarget {
namespace {

// How far a mark may lie from its annotated feature, over the eyes' distance (features lie
// half of that apart and more). Measured: under 0.25 but on the smallest faces (einstein.jpg,
// 70 px at the network's scale: 0.37 for an eye, 0.36 for the nose; breakingbad's mouth 0.33).
constexpr double kMarkTolerance = 0.4;

cv::Rect2d BoundsOf(const Points& p) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const auto& q : p)
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  return {x0, y0, x1 - x0, y1 - y0};
}

double Overlap(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double i = (a & b).area();
  return i / (a.area() + b.area() - i);
}

// A detection on the face whose 68 points are `truth` (a photo may show others): its box over
// theirs, its marks on the eyes' centres, the nose's tip and the mouth's corners.
void CheckOnFace(const std::vector<CnnFace>& faces, const Points& truth) {
  REQUIRE_FALSE(faces.empty());
  const CnnFace& f =
      *std::max_element(faces.begin(), faces.end(), [&](const auto& a, const auto& b) {
        return Overlap(a.box, BoundsOf(truth)) < Overlap(b.box, BoundsOf(truth));
      });
  CHECK(Overlap(f.box, BoundsOf(truth)) > 0.4);
  const FaceLayout l = Ibug68Layout();
  const double eyes = EyeDistance(truth, l);
  const std::array<cv::Point2d, 5> want = {Centroid(truth, l.eyes[0]), Centroid(truth, l.eyes[1]),
                                           truth[30], truth[48], truth[54]};
  for (int m = 0; m < 5; ++m) {
    INFO("mark " << m);
    CHECK(cv::norm(f.marks[m] - want[m]) / eyes < kMarkTolerance);
  }
}

}  // namespace

TEST_CASE("YuNet finds real faces, its box and five points on them", "[track][cnn]") {
  const CnnFaceDetector detector;
  for (const std::string& name : testing::RealPhotos()) {
    INFO(name);
    const testing::TestPhoto photo = testing::LoadTestPhoto(name);
    CheckOnFace(detector.Detect(photo.image), photo.points);
  }
  CHECK(detector.Detect(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(90))).empty());
  CHECK_THROWS_WITH(CnnFaceDetector("/nonexistent/yunet.onnx"),
                    Catch::Contains("no such face detector model"));
}

TEST_CASE("YuNet finds a head held turned where dlib's detector does not", "[track][cnn]") {
  const CnnFaceDetector cnn;
  const LandmarkDetector68 dlib;
  int dlib_found = 0;
  for (const char* pose : {"yaw=60", "yaw=-60", "yaw=70", "yaw=-70"}) {
    INFO(pose);
    const testing::TurningHead clip(pose, 20000, false, true);  // held at the angle
    Points truth;
    const cv::Mat frame = clip.Frame(0, &truth);
    dlib_found += !dlib.DetectFaces(frame, 640).empty();
    const auto faces = cnn.Detect(frame);
    REQUIRE_FALSE(faces.empty());
    CHECK(Overlap(faces.front().box, BoundsOf(truth)) > 0.3);
  }
  CHECK(dlib_found == 0);
}

}  // namespace retarget
