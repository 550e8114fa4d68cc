#include "stages/composite/grain.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <opencv2/imgproc.hpp>

#include "stages/composite/follow.h"

namespace retarget::composite {

double HighFrequency(const cv::Mat& image, const cv::Mat& mask) {
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return 0;
  const cv::Rect grown =
      (box - cv::Point(3, 3) + cv::Size(6, 6)) & cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat grey, blurred;
  image(grown).convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, blurred, {0, 0}, 1.0);
  cv::Scalar m, s;
  cv::meanStdDev(grey - blurred, m, s, mask(grown));
  return s[0];
}

// A blur below this sigma (px) leaves 8-bit pixels as they are; grain below this spread too.
constexpr double kLeastBlurSigma = 0.2, kLeastGrain = 0.25;

void MatchGrain(cv::Mat& face_bgr, const cv::Mat& frame_bgr, const cv::Mat& face_cheeks,
                const cv::Mat& frame_cheeks, const CompositeOptions& options, CompositeState* state,
                bool primed, uint64_t seed) {
  // Grey only around the cheeks (with room for the blurs below).
  auto around = [](const cv::Mat& mask, int margin) {
    const cv::Rect box = cv::boundingRect(mask);
    return (box - cv::Point(margin, margin) + cv::Size(2 * margin, 2 * margin)) &
           cv::Rect(0, 0, mask.cols, mask.rows);
  };
  const cv::Rect face_box = around(face_cheeks, 12), frame_box = around(frame_cheeks, 4);
  cv::Mat patch, frame_grey;
  cv::cvtColor(face_bgr(face_box), patch, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame_bgr(frame_box), frame_grey, cv::COLOR_BGR2GRAY);
  const cv::Mat patch_mask = face_cheeks(face_box);
  const double want = HighFrequency(frame_grey, frame_cheeks(frame_box));
  const double have = HighFrequency(patch, patch_mask);
  // Each amount is a continuous function of the two energies (0 where they agree) and
  // follows its previous frame's: a decision that switched at a threshold made the face turn
  // sharper or softer from one frame to the next.
  double blur = 0;
  if (have > want) {
    // The blur that brings the energy down to the performer's: bracketed among a few, then
    // interpolated (the energy falls smoothly with the blur).
    double s0 = 0, e0 = have;
    cv::Mat blurred;
    for (const double s : {0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0}) {
      cv::GaussianBlur(patch, blurred, {0, 0}, s);
      const double e = HighFrequency(blurred, patch_mask);
      blur = s;
      if (e <= want) {
        blur = s0 + (s - s0) * (e0 - want) / std::max(1e-9, e0 - e);
        break;
      }
      s0 = s, e0 = e;
    }
  }
  // A softer photo is sharpened (its own detail brought up, an unsharp mask whose amount
  // raises the energy about in proportion).
  const double sharpen = have < want ? std::clamp(want / std::max(have, 1e-6) - 1, 0.0, 1.5) : 0;
  Follow(&state->blur_sigma, blur, options.temporal_smoothing, primed);
  Follow(&state->sharpen, sharpen, options.temporal_smoothing, primed);
  // Both as followed (while one eases out the other eases in); a sigma this small is the
  // identity, as is a sharpening of 0.
  if (state->blur_sigma > kLeastBlurSigma) {
    cv::GaussianBlur(face_bgr, face_bgr, {0, 0}, state->blur_sigma);
    cv::GaussianBlur(patch, patch, {0, 0}, state->blur_sigma);
  }
  if (state->sharpen > 0) {
    cv::Mat soft;
    cv::GaussianBlur(face_bgr, soft, {0, 0}, 1.0);
    cv::addWeighted(face_bgr, 1 + state->sharpen, soft, -state->sharpen, 0, face_bgr);
  }
  const double now =
      (state->blur_sigma > kLeastBlurSigma ? HighFrequency(patch, patch_mask) : have) *
      (1 + state->sharpen);
  // What detail cannot bring is sensor noise: grain, kept short of the video's (noise that
  // is not there would be worse than a little less of it). White noise keeps about 0.8 of its
  // spread through the high-pass above.
  const double goal = 0.85 * want;
  const double grain = now < goal ? std::sqrt(goal * goal - now * now) / 0.8 : 0.0;
  Follow(&state->grain, grain, options.temporal_smoothing, primed);
  if (state->grain > kLeastGrain) {
    cv::Mat noise(face_bgr.size(), CV_16S);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, state->grain);
    cv::Mat wide, noise3;
    face_bgr.convertTo(wide, CV_16SC3);
    cv::merge(std::vector<cv::Mat>{noise, noise, noise}, noise3);
    wide += noise3;
    wide.convertTo(face_bgr, CV_8UC3);
  }
}

}  // namespace retarget::composite
