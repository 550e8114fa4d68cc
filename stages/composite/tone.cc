#include "stages/composite/tone.h"

#include <algorithm>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "stages/composite/blend.h"
#include "stages/composite/follow.h"

namespace retarget::composite {

cv::Mat Replicated(const cv::Mat& one, int channels) {
  if (channels == 1) return one;
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>(channels, one), out);
  return out;
}

cv::Mat MaskedLowPass(const cv::Mat& image, const cv::Mat& mask, double sigma, cv::Mat* support) {
  const int factor = std::max(1, int(sigma / 3.0));
  const cv::Size small(std::max(1, image.cols / factor), std::max(1, image.rows / factor));
  cv::Mat weight, value;
  mask.convertTo(weight, CV_32F, 1.0 / 255);
  value = image.mul(Replicated(weight, image.channels()));
  cv::resize(value, value, small, 0, 0, cv::INTER_AREA);
  cv::resize(weight, weight, small, 0, 0, cv::INTER_AREA);
  const double s = sigma / factor;
  cv::GaussianBlur(value, value, {0, 0}, s);
  cv::GaussianBlur(weight, weight, {0, 0}, s);
  cv::Mat low = value / Replicated(cv::max(weight, 1e-4), image.channels());
  cv::resize(low, low, image.size(), 0, 0, cv::INTER_LINEAR);
  if (support) cv::resize(weight, *support, image.size(), 0, 0, cv::INTER_LINEAR);
  return low;
}

ToneMap Tone(const WorkScale& w, double unit, const CompositeOptions& options,
             CompositeState* state, bool primed) {
  Follow(&state->subject_std, w.face_colour.spread, options.temporal_smoothing, primed);
  Follow(&state->performer_std, w.frame_colour.spread, options.temporal_smoothing, primed);
  const double sigma = std::max(1.0, options.color_sigma_frac * unit * w.scale);
  std::vector<cv::Mat> face, theirs, own;
  cv::split(w.face, face);
  cv::split(MaskedLowPass(w.frame, w.frame_skin, sigma), theirs);
  cv::split(MaskedLowPass(w.face, w.face_skin, sigma), own);
  std::vector<cv::Mat> toned(3);
  toned[0] = face[0] + theirs[0] - own[0];
  cv::Mat dark;  // 8-bit Lab: L 20..70 is 8..28 of 100
  cv::min(cv::max((face[0] - 20.0) / 50.0, 0.0), 1.0, dark);
  for (int c = 1; c < 3; ++c) {
    const double gain = std::clamp(state->performer_std[c] / state->subject_std[c], 0.5, 1.2);
    const cv::Mat chroma = (face[c] - own[c]) * gain + theirs[c];
    toned[c] = face[c] + dark.mul(chroma - face[c]);
  }
  cv::Mat toned_lab;
  cv::merge(toned, toned_lab);
  return {LabToBgr(toned_lab) - LabToBgr(w.face)};
}

cv::Mat ApplyTone(const cv::Mat& face_bgr, const ToneMap& t, int factor) {
  const cv::Size size = face_bgr.size();
  const cv::Mat delta = Upscaled(t.bgr, factor, size);
  cv::Mat toned(size, CV_8UC3);
  const int n = 3 * size.width;
  for (int r = 0; r < size.height; ++r) {
    const uchar* p = face_bgr.ptr<uchar>(r);
    const float* d = delta.ptr<float>(r);
    uchar* o = toned.ptr<uchar>(r);
    int x = 0;
    for (; x + 16 <= n; x += 16) {
      cv::v_float32x4 f[4];
      ToFloats(cv::v_load(p + x), f);
      for (int q = 0; q < 4; ++q) f[q] = f[q] + cv::v_load(d + x + 4 * q);
      cv::v_store(o + x, FromFloats(f));
    }
    for (; x < n; ++x) o[x] = cv::saturate_cast<uchar>(p[x] + d[x]);
  }
  return toned;
}

}  // namespace retarget::composite
