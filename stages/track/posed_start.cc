#include "stages/track/posed_start.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <vector>

#include "base/error.h"
#include "face/face_layout.h"
#include "stages/rig/factorization.h"
#include "stages/rig/mean_face.h"

namespace retarget {

namespace {

// The face frame's size in the mean face's millimetres (about the eyes' outer corners apart).
constexpr double kFaceFrameMm = 100;

// The five features a face detector marks, of ibug68 points (2-D or 3-D), in CnnFace's order.
template <class P>
std::vector<P> FiveMarksOf(const std::vector<P>& points) {
  static const FaceLayout layout = Ibug68Layout();
  constexpr int kNoseTip = 30;
  return {Centroid(points, layout.eyes[0]), Centroid(points, layout.eyes[1]), points[kNoseTip],
          points[layout.mouth_corners[0]], points[layout.mouth_corners[1]]};
}

}  // namespace

cv::Rect BoxOf(const Points& p) {
  std::vector<cv::Point2f> f(p.begin(), p.end());
  const cv::Rect2f b = cv::boundingRect(f);
  const float side = std::max(b.width, b.height);
  const cv::Point2f c(b.x + b.width / 2, b.y + b.height / 2);
  return {cvRound(c.x - side / 2), cvRound(c.y - side / 2), cvRound(side), cvRound(side)};
}

FaceFrame FaceFrameOf(const Points& p) {
  if (p.size() == 68) {
    Points rigid(p.size(), cv::Point2d(NAN, NAN));
    cv::Point2d sum(0, 0);
    for (int k = 27; k <= 47; ++k) rigid[k] = p[k], sum += p[k];
    try {
      const OrthoCamera camera = FitOrthoCamera(Ibug68MeanFace(), rigid);
      return {sum * (1.0 / 21), camera.scale * kFaceFrameMm};
    } catch (const RunError&) {
    }
  }
  const cv::Rect b = BoxOf(p);
  return {cv::Point2d(b.x + b.width / 2.0, b.y + b.height / 2.0), double(std::max(1, b.width))};
}

cv::Rect SeedBoxOf(const Points& points, const cv::Vec3d& relation) {
  const FaceFrame f = FaceFrameOf(points);
  const double side = relation[2] * f.size;
  const double cx = f.centre.x + relation[0] * f.size;
  const double cy = f.centre.y + relation[1] * f.size;
  return {cvRound(cx - side / 2), cvRound(cy - side / 2), cvRound(side), cvRound(side)};
}

std::optional<Points> PosedMeanFace(const std::array<cv::Point2d, 5>& marks) {
  const auto& mean = Ibug68MeanFace();
  const std::vector<cv::Point3d> world = FiveMarksOf(mean);
  try {
    const OrthoCamera camera = FitOrthoCamera(world, Points(marks.begin(), marks.end()));
    Points posed;
    for (const auto& x : mean) posed.push_back(camera.Project(x));
    return posed;
  } catch (const RunError&) {
    return std::nullopt;
  }
}

double MarksDisagreement(const Points& points, const std::array<cv::Point2d, 5>& marks) {
  const Points features = FiveMarksOf(points);
  const double eyes = std::max(1e-9, cv::norm(marks[1] - marks[0]));
  double worst = 0;
  for (int m = 0; m < 5; ++m) worst = std::max(worst, cv::norm(features[m] - marks[m]) / eyes);
  return worst;
}

}  // namespace retarget
