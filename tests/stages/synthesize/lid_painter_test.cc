// The lid painter: the lash band measured in a photo, and a shut eye drawn with skin above its
// lashes instead of the lashes stretched.
#include "stages/synthesize/lid_painter.h"

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

namespace retarget {
namespace {

// An eye 100 px wide, level, its upper lid at y = 100; a dark band `lash_px` high above the
// lid, skin above it up to a dark brow at y = 40..50.
cv::Mat EyeImage(int lash_px, Points* eye, Points* brow) {
  cv::Mat gray(200, 200, CV_8U, cv::Scalar(190));
  cv::rectangle(gray, cv::Rect(40, 100 - lash_px, 120, lash_px), 30, cv::FILLED);
  cv::rectangle(gray, cv::Rect(40, 40, 120, 10), 40, cv::FILLED);
  *eye = {{50, 110}, {83, 100}, {117, 100}, {150, 110}, {117, 120}, {83, 120}};
  *brow = {{45, 45}, {72, 45}, {100, 45}, {127, 45}, {155, 45}};
  return gray;
}

}  // namespace

TEST_CASE("The lash band's height is read where its dark gives way to skin", "[synthesize][lids]") {
  for (int lash_px : {8, 15, 22}) {
    INFO(lash_px << " px of lashes above a lid 100 px wide");
    Points eye, brow;
    const cv::Mat gray = EyeImage(lash_px, &eye, &brow);
    CHECK(LashShare(gray, eye, brow) == Approx(lash_px / 100.0).margin(0.015));
  }
  // Nothing dark above the lid: the default, not a guess from noise.
  Points eye, brow;
  cv::Mat plain = EyeImage(1, &eye, &brow);
  plain.setTo(190);
  CHECK(LashShare(plain, eye, brow) == kDefaultLashShare);
}

TEST_CASE("A shut eye is drawn with skin over it, its lashes as thin as in the photo",
          "[synthesize][lids]") {
  // A photo: skin 190, lashes 30 for 12 px above the upper lid, a dark brow, the eye white
  // 230 between the lids and the skin under the lower lid 180.
  Points eye, brow;
  cv::Mat gray = EyeImage(12, &eye, &brow);
  cv::rectangle(gray, cv::Rect(50, 100, 100, 20), 230, cv::FILLED);
  cv::rectangle(gray, cv::Rect(30, 121, 140, 60), 180, cv::FILLED);
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  Points photo_points(68, cv::Point2d(100, 150));
  for (int i = 0; i < 6; ++i) photo_points[36 + i] = eye[i], photo_points[42 + i] = eye[i];
  for (int i = 0; i < 5; ++i) photo_points[17 + i] = brow[i], photo_points[22 + i] = brow[i];
  const LidPainter painter({{bgr, photo_points}}, Ibug68Layout());
  // Drawn shut: the upper lid down on the lower (20 px lower than at rest), over a face that
  // shows the mesh's stretched dark band there (filled dark here).
  Points drawn = photo_points;
  for (int k : {37, 38, 43, 44}) drawn[k].y = 120;
  SynthesizedFace face;
  face.roi = {0, 0, 200, 200};
  face.bgr = cv::Mat(200, 200, CV_8UC3, cv::Scalar(30, 30, 30));
  painter.Paint(&face, drawn, photo_points, {{0, 1.0}}, {200, 200});
  cv::Mat out;
  cv::cvtColor(face.bgr, out, cv::COLOR_BGR2GRAY);
  // Above the drawn lashes (120 - 12 px) the lid is skin (from under the eye, 180), not the
  // stretched band; the lashes stay a thin dark line along the lid.
  CHECK(cv::mean(out(cv::Rect(85, 92, 30, 10)))[0] > 150);
  CHECK(cv::mean(out(cv::Rect(85, 112, 30, 6)))[0] < 80);
  // At rest nothing is painted.
  SynthesizedFace open = face;
  open.bgr = cv::Mat(200, 200, CV_8UC3, cv::Scalar(30, 30, 30));
  painter.Paint(&open, photo_points, photo_points, {{0, 1.0}}, {200, 200});
  CHECK(cv::countNonZero(open.bgr.reshape(1) != 30) == 0);
}

}  // namespace retarget
