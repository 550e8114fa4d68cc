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

namespace {

// A photo: skin 190, lashes 30 for 12 px above the upper lid, a dark brow, the eye white
// 230 between the lids and the skin under the lower lid 180; its 68 points.
cv::Mat EyePhoto(Points* points) {
  Points eye, brow;
  cv::Mat gray = EyeImage(12, &eye, &brow);
  cv::rectangle(gray, cv::Rect(50, 100, 100, 20), 230, cv::FILLED);
  cv::rectangle(gray, cv::Rect(30, 121, 140, 60), 180, cv::FILLED);
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  *points = Points(68, cv::Point2d(100, 150));
  for (int i = 0; i < 6; ++i) (*points)[36 + i] = eye[i], (*points)[42 + i] = eye[i];
  for (int i = 0; i < 5; ++i) (*points)[17 + i] = brow[i], (*points)[22 + i] = brow[i];
  return bgr;
}

// The face as the mesh draws it shut: the photo, with the band the mesh stretches over the
// eye (lashes and all) dark from the brow down to the lower lid.
SynthesizedFace MeshDrawnShut(const cv::Mat& photo) {
  SynthesizedFace face;
  face.roi = {0, 0, photo.cols, photo.rows};
  face.bgr = photo.clone();
  cv::rectangle(face.bgr, cv::Rect(45, 55, 110, 65), cv::Scalar(30, 30, 30), cv::FILLED);
  return face;
}

cv::Mat Gray(const SynthesizedFace& face) {
  cv::Mat out;
  cv::cvtColor(face.bgr, out, cv::COLOR_BGR2GRAY);
  return out;
}

// The lid painter's output (grey) over the mesh's shut face, the photo's upper lids drawn at
// `first_y` (37, 43) and `second_y` (38, 44); at rest they lie at 100.
cv::Mat PaintedShut(double first_y, double second_y) {
  Points photo_points;
  const cv::Mat photo = EyePhoto(&photo_points);
  const LidPainter painter({{photo, photo_points}}, Ibug68Layout());
  Points drawn = photo_points;
  for (int k : {37, 43}) drawn[k].y = first_y;
  for (int k : {38, 44}) drawn[k].y = second_y;
  SynthesizedFace face = MeshDrawnShut(photo);
  painter.Paint(&face, drawn, photo_points, {{0, 1.0}}, photo.size());
  return Gray(face);
}

}  // namespace

TEST_CASE("A shut eye is drawn with skin over it and its lashes a thin line",
          "[synthesize][lids]") {
  // Drawn shut: the upper lid down on the lower (20 px lower than at rest).
  const cv::Mat out = PaintedShut(120, 120);
  // Above the lashes the lid is skin as under the eye (180), not the stretched band (30).
  CHECK(cv::mean(out(cv::Rect(85, 96, 30, 10)))[0] > 160);
  // The lashes: a dark line along the lid, as high as the photo's (12 px, the lid to the
  // lashes' top), the skin beneath as drawn.
  for (int x : {80, 100, 120}) {
    INFO("column " << x);
    int dark = 0;
    for (int y = 100; y < 121; ++y) dark += out.at<uchar>(y, x) < 100;
    CHECK(dark >= 2);
    CHECK(dark <= 12);
  }
  // At rest nothing is painted.
  Points photo_points;
  const cv::Mat photo = EyePhoto(&photo_points);
  CHECK(cv::countNonZero(PaintedShut(100, 100) != Gray(MeshDrawnShut(photo))) == 0);
}

TEST_CASE("A shut lid's line is an arc along the lower lid, its two points' difference gone",
          "[synthesize][lids]") {
  // Shut, the two upper points 4 px apart in height (as a fit leaves them), the lower lid level.
  const cv::Mat out = PaintedShut(116, 120);
  // The lash line's middle height in a column (its darkest run's centre).
  auto line_at = [&](int x) {
    double sum = 0;
    int n = 0;
    for (int y = 95; y < 125; ++y)
      if (out.at<uchar>(y, x) < 100) sum += y, ++n;
    return n ? sum / n : NAN;
  };
  // Symmetric as the lower lid is, within a px; the points alone would bend it by 4.
  CHECK(std::abs(line_at(83) - line_at(117)) < 1.0);
  // And it runs as an arc: lowest in the middle, rising toward the corners.
  CHECK(line_at(100) > line_at(70));
  CHECK(line_at(100) > line_at(130));
}

}  // namespace retarget
