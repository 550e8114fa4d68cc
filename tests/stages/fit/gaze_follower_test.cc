#include "stages/fit/gaze_follower.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

namespace retarget {

TEST_CASE("The gaze is held steady, a glance followed at once, held under the lids", "[fit]") {
  GazeFollower follower({0.5, -0.1});
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  // Still eyes read with a tracker's noise: the followed gaze moves far less.
  double raw = 0, followed = 0;
  cv::Point2d last_raw(0.5, -0.1), last(0.5, -0.1);
  for (int i = 0; i < 60; ++i) {
    const cv::Point2d reading(0.5 + noise(rng), -0.1 + noise(rng));
    const cv::Point2d g = *follower.Follow(reading, 0.9);
    if (i > 0) raw += cv::norm(reading - last_raw), followed += cv::norm(g - last);
    last_raw = reading, last = g;
  }
  CHECK(followed < 0.6 * raw);
  // A glance to the corner: most of the way in its first frame.
  const cv::Point2d aside = *follower.Follow(cv::Point2d(0.75, -0.1), 0.9);
  CHECK(aside.x > 0.7);
  // The lids cover the iris: held where it was.
  const auto held = follower.Follow(std::nullopt, 0);
  REQUIRE(held);
  CHECK(held->x == Approx(aside.x));
  CHECK(follower.Follow(cv::Point2d(0.2, 0.3), 0.1)->x == Approx(aside.x));  // not sure: held
  CHECK(follower.rest().x == Approx(0.5));                                   // given, it stays
}

TEST_CASE("The gaze's rest is the clip's median, or learnt as the frames come", "[fit]") {
  CHECK(std::isnan(RestGaze({{0.5, 0}, {0.5, 0}}).x));  // too few
  const cv::Point2d rest =
      RestGaze({{0.5, -0.1}, {0.52, -0.1}, {0.9, 0.2}, {0.48, -0.12}, {0.51, -0.1}, {0.1, 0}});
  CHECK(rest.x == Approx(0.51).margin(0.011));
  CHECK(rest.y == Approx(-0.1).margin(1e-9));
  GazeFollower online;
  CHECK_FALSE(online.Follow(std::nullopt, 0));  // nothing yet
  for (int i = 0; i < 30; ++i) online.Follow(cv::Point2d(0.45, -0.05), 0.9);
  CHECK(online.rest().x == Approx(0.45).margin(1e-6));
}

}  // namespace retarget
