// The tracker's fusion of flow and predictor on made-up readings: a rigid point one reading
// alone moves away from the others is not taken from that reading.
#include <catch2/catch.hpp>

#include "stages/track/point_fusion.h"

namespace retarget {

namespace {

// A face of 68 points on a grid, 200 px across.
Points Face() {
  Points p;
  for (int k = 0; k < 68; ++k) p.emplace_back(100 + 25 * (k % 9), 100 + 25 * (k / 9));
  return p;
}

Points Moved(Points p, cv::Point2d by) {
  for (auto& q : p) q += by;
  return p;
}

constexpr double kSize = 200;  // the face's size: reach 0.04 of it, 8 px
constexpr double kTolerancePx = 1e-9;

}  // namespace

TEST_CASE("A rigid point the flow alone drags away is the predictor's", "[track][fusion]") {
  // An eye corner (39) whose flow window the iris dragged 12 px in a saccade; the head moved
  // 3 px, which both readings see.
  const Points previous = Face(), now = Moved(Face(), {3, 0});
  Points flowed = now;
  flowed[39].x -= 12;
  const Points fused = FusePoints(previous, now, flowed, kSize, {});
  CHECK(cv::norm(fused[39] - now[39]) < kTolerancePx);
  CHECK(cv::norm(fused[45] - now[45]) < kTolerancePx);
}

TEST_CASE("An eye corner the iris drags a little each frame in a saccade stays with the head",
          "[track][fusion]") {
  // A saccade's iris, 8 px a frame along the eye (0.11 of its 75 px width), drags the flow's
  // inner corner (39) 3 px a frame, under the reach, while the head holds still and the
  // predictor reads the corner where it is, 1 px to either side.
  FusionOptions carried;
  carried.corner_carry = 1;
  const IrisMotion saccade = {cv::Point2d(-8, 0), cv::Point2d(-8, 0)};
  const Points truth = Face();
  const auto dragged = [](Points p) {
    p[39].x -= 3;
    return p;
  };
  // The corner's largest distance from the truth over a dozen frames of this.
  const auto drift = [&](const FusionOptions& options, const IrisMotion& irises) {
    Points track = truth;
    double off = 0;
    for (int frame = 0; frame < 12; ++frame) {
      Points predicted = truth;
      predicted[39].x += frame % 2 ? 1 : -1;
      track = FusePoints(track, predicted, dragged(track), kSize, options, irises);
      off = std::max(off, cv::norm(track[39] - truth[39]));
    }
    return off;
  };
  CHECK(drift(carried, saccade) < 1.0);
  // The eyes move together: where the locator missed one iris, the other's motion tells.
  CHECK(drift(carried, {cv::Point2d(-8, 0), cv::Point2d(NAN, NAN)}) < 1.0);
  // Its own flow taken, the corner drifts until the two readings part and it jumps back:
  // without the carry, and with it where the irises were not seen (a blink, whose lids
  // cover them, and where the corners' flow is the better reading) or hold still.
  CHECK(drift({}, saccade) > 5);
  CHECK(drift(carried, kIrisesUnseen) > 5);
  CHECK(drift(carried, {cv::Point2d(0, 0), cv::Point2d(0.3, 0)}) > 5);
  // An iris moving across the eye, along the lids, does not drag the corners along it.
  CHECK(drift(carried, {cv::Point2d(0, -8), cv::Point2d(0, -8)}) > 5);
  // A head moving fast (0.4 of the eye's width a frame) blurs what tells a saccade: the
  // corner's own flow is kept, pulled a fifth of the way to the predictor's.
  const Points ahead = Moved(truth, {30, 0});
  const Points fast = FusePoints(truth, ahead, dragged(ahead), kSize, carried,
                                 {cv::Point2d(22, 0), cv::Point2d(22, 0)});
  CHECK(fast[39].x == Approx(ahead[39].x - 3 * 0.8));
}

TEST_CASE(
    "A rigid point the flow carried wrongly on a frame without a prediction is carried "
    "with the head, the reading pulling only a little",
    "[track][fusion]") {
  // Between predictions both readings are the flow's.
  const Points previous = Face(), now = Moved(Face(), {0, 2});
  Points flowed = now;
  flowed[45].x -= 14;
  const Points fused = FusePoints(previous, flowed, flowed, kSize, {});
  // The common motion, with a fifth of the stray reading.
  CHECK(cv::norm(fused[45] - (now[45] + cv::Point2d(-14 * 0.2, 0))) < 1e-6);
}

TEST_CASE(
    "A rigid point the predictor alone misreads moves a fifth of the way, and a lasting "
    "reading is reached",
    "[track][fusion]") {
  const Points previous = Face();
  Points predicted = previous;
  predicted[30].y += 12;  // the nose tip moved by a shadow
  const Points fused = FusePoints(previous, predicted, previous, kSize, {});
  CHECK(fused[30].y - previous[30].y == Approx(0.2 * 12));
  // The predictor keeps saying so: within its reach after two frames, then pulled as any
  // agreeing point, a fifth of the way each frame (12 * 0.8^12 = 0.8 px).
  Points track = previous;
  for (int frame = 0; frame < 12; ++frame) track = FusePoints(track, predicted, track, kSize, {});
  CHECK(cv::norm(track[30] - predicted[30]) < 1.0);
}

TEST_CASE("Points an expression moves follow the predictor where the two part", "[track][fusion]") {
  // A blink's lid (38) and a fast mouth (57) that the flow lags.
  const Points previous = Face();
  Points predicted = previous;
  predicted[38].y += 10, predicted[57].y += 15;
  const Points fused = FusePoints(previous, predicted, previous, kSize, {});
  CHECK(cv::norm(fused[38] - predicted[38]) < kTolerancePx);
  CHECK(cv::norm(fused[57] - predicted[57]) < kTolerancePx);
  // A head moving fast, which the flow lags on every rigid point alike: the predictor's.
  const Points ahead = Moved(previous, {15, 0});
  const Points moved = FusePoints(previous, ahead, previous, kSize, {});
  for (int k : kIbug68RigidPoints) CHECK(cv::norm(moved[k] - ahead[k]) < kTolerancePx);
}

TEST_CASE("A mouth the predictor reads jumping with its upper lip is its misreading",
          "[track][fusion]") {
  // The predictor drops the whole mouth 16 px onto the chin's fold while the head moves 2 px
  // and the flow follows the lips with it.
  const Points previous = Face(), now = Moved(Face(), {2, 0});
  Points predicted = now;
  for (int k = kIbug68Mouth[0]; k <= kIbug68Mouth[1]; ++k) predicted[k].y += 16;
  const Points fused = FusePoints(previous, predicted, now, kSize, {});
  // Pulled a fifth of the way, as a strayed point: a glide, were the predictor right.
  for (int k = kIbug68Mouth[0]; k <= kIbug68Mouth[1]; ++k)
    CHECK(cv::norm(fused[k] - (now[k] + cv::Point2d(0, 0.2 * 16))) < 1e-6);
  // A mouth opening fast, which the flow lags: the lower lip and jaw dropping and the upper
  // lip's inner edge rolling up, its outer edge staying; the predictor's to follow.
  Points speaking = now;
  for (int k : {56, 57, 58, 65, 66, 67}) speaking[k].y += 16;
  for (int k : {61, 62, 63}) speaking[k].y -= 10;
  const Points opened = FusePoints(previous, speaking, now, kSize, {});
  for (int k : {56, 57, 58, 61, 62, 63, 65, 66, 67})
    CHECK(cv::norm(opened[k] - speaking[k]) < kTolerancePx);
  // So is a head moving fast, the lips with it, which the flow lags everywhere alike.
  const Points ahead = Moved(previous, {0, 15});
  const Points moved = FusePoints(previous, ahead, previous, kSize, {});
  for (int k = kIbug68Mouth[0]; k <= kIbug68Mouth[1]; ++k)
    CHECK(cv::norm(moved[k] - ahead[k]) < kTolerancePx);
}

}  // namespace retarget
