#include "stages/composite/compositor.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <algorithm>
#include <cmath>

namespace retarget {

const OptionTable<CompositeOptions>& CompositeOptions::Table() {
  static const auto table =
      OptionTable<CompositeOptions>("composite")
          .Choice("mode", &CompositeOptions::mode,
                  {{"feather", BlendMode::kFeather}, {"poisson", BlendMode::kPoisson}},
                  "how the face edge blends: soft alpha edge, or Poisson (gradient) blending")
          .Int("feather_px", &CompositeOptions::feather_px, 0, 200,
               "width of the soft edge inside the face outline")
          .Bool("color_correct", &CompositeOptions::color_correct,
                "match the face's low-frequency colour to the reference face under it")
          .Real("color_sigma_frac", &CompositeOptions::color_sigma_frac, 0.01, 1.0,
                "blur of the lighting match, as a share of the face size")
          .Int("fade_frames", &CompositeOptions::fade_frames, 0, 1000,
               "video: frames over which the face fades back in after frames without one");
  return table;
}

namespace {

cv::Mat OutlineMask(const Points& points, const std::vector<int>& outline, const cv::Rect& roi) {
  std::vector<cv::Point> polygon;
  if (outline.empty()) {
    std::vector<cv::Point2f> all(points.begin(), points.end()), hull;
    cv::convexHull(all, hull);
    for (const auto& p : hull)
      polygon.emplace_back(cvRound(p.x - float(roi.x)), cvRound(p.y - float(roi.y)));
  } else {
    for (int i : outline)
      polygon.emplace_back(cvRound(points[i].x - roi.x), cvRound(points[i].y - roi.y));
  }
  cv::Mat mask = cv::Mat::zeros(roi.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, 255, cv::LINE_8);
  return mask;
}

// Alpha rising smoothly (smoothstep) with the distance inside the mask's edge, where the
// ROI's edge counts as an edge: 0 on and outside it, 1 from r px in; every pixel outside
// the mask keeps exactly 0. The distance is smooth, so it is computed on the mask scaled
// down as far as the ramp keeps about 6 px (shrunk to where the mask is whole, so it
// stays inside), and scaled back up.
// `mask` has pixels set; `peak` is the largest alpha.
cv::Mat FeatherAlpha(const cv::Mat& mask, int r, float* peak) {
  cv::Mat alpha;
  if (r == 0) {
    mask.convertTo(alpha, CV_32F, 1.0 / 255);
    *peak = 1.f;
    return alpha;
  }
  const int f = std::clamp(r / 6, 1, 4);
  cv::Mat small = mask;
  if (f > 1) {
    // Padded (outside the ROI is outside the mask) to whole small pixels: OpenCV's fast
    // area averaging, and the way back up is an exact factor f.
    cv::Mat padded;
    cv::copyMakeBorder(mask, padded, 0, (f - mask.rows % f) % f, 0, (f - mask.cols % f) % f,
                       cv::BORDER_CONSTANT, 0);
    cv::resize(padded, small, {padded.cols / f, padded.rows / f}, 0, 0, cv::INTER_AREA);
    cv::threshold(small, small, 254, 255, cv::THRESH_BINARY);
  }
  cv::Mat inside, distance;
  cv::copyMakeBorder(small, inside, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(inside, distance, cv::DIST_L2, cv::DIST_MASK_5);
  distance = distance(cv::Rect(1, 1, small.cols, small.rows));
  // Full-size pixels from the small distance: 1 px in a small pixel is f px.
  const float scale = float(f) / float(r), offset = 1.f / float(r);
  cv::Mat ramp(distance.size(), CV_32F);
  *peak = 0;  // scaled up, a small pixel's alpha reaches the full pixels at its centre
  for (int y = 0; y < ramp.rows; ++y) {
    const float* d = distance.ptr<float>(y);
    float* a = ramp.ptr<float>(y);
    for (int x = 0; x < ramp.cols; ++x) {
      const float t = std::clamp(d[x] * scale - offset, 0.f, 1.f);
      a[x] = t * t * (3.f - 2.f * t);
      *peak = std::max(*peak, a[x]);
    }
  }
  if (f > 1) {
    cv::resize(ramp, alpha, {ramp.cols * f, ramp.rows * f}, 0, 0, cv::INTER_LINEAR);
    alpha = alpha(cv::Rect(0, 0, mask.cols, mask.rows));
  } else {
    alpha = ramp;
  }
  alpha.setTo(0, mask == 0);
  return alpha;
}

// The lighting match of the synthesized face to the reference under it, in YCbCr terms
// (linear in BGR, so it costs a few operations a pixel where Lab needs two conversions):
// luma follows the reference locally, as the ratio of the two Gaussian-weighted means over
// the mask (bounded), chroma by one shift of the mean difference, so the skin tone agrees
// without blotches. Keeping Cb and Cr while scaling Y by k adds (k - 1) Y to each channel;
// shifting only chroma adds to channel c the mean difference of c - Y.
struct LightingMatch {
  cv::Mat gain;     // roi-sized float: k - 1
  cv::Mat luma;     // the synthesized face's Y, 8-bit
  cv::Vec3f shift;  // per channel, BGR
};

// Gaussian-weighted mean over the mask of the two lumas, as their ratio k, given as the gain
// k - 1. Low-frequency by definition, so computed on copies scaled down until sigma is about
// 4 px: a large sigma at full size costs tens of milliseconds per frame.
cv::Mat LumaGain(const cv::Mat& ref_luma, const cv::Mat& syn_luma, const cv::Mat& mask,
                 double sigma) {
  // A whole number of pixels per small pixel, over the part of the ROI they fill: OpenCV's
  // fast area averaging (a fractional factor takes its general path, several times slower).
  const int factor = std::max(1, int(sigma / 4.0));
  const cv::Size small(std::max(1, mask.cols / factor), std::max(1, mask.rows / factor));
  const cv::Rect whole(0, 0, std::min(mask.cols, small.width * factor),
                       std::min(mask.rows, small.height * factor));
  const double s = sigma / factor;
  auto masked_low = [&](const cv::Mat& luma) {
    cv::Mat inside, low;
    cv::bitwise_and(luma(whole), mask(whole), inside);  // the mask is 0 or 255
    cv::resize(inside, low, small, 0, 0, cv::INTER_AREA);
    low.convertTo(low, CV_32F);
    cv::GaussianBlur(low, low, {0, 0}, s);
    return low;
  };
  cv::Mat weight;
  cv::resize(mask(whole), weight, small, 0, 0, cv::INTER_AREA);
  weight.convertTo(weight, CV_32F, 1.0 / 255);
  cv::GaussianBlur(weight, weight, {0, 0}, s);
  const cv::Mat ref = masked_low(ref_luma), syn = masked_low(syn_luma);
  // (ref / w + 1) / (syn / w + 1): the +1 keeps black from dividing by zero.
  cv::Mat gain(small, CV_32F);
  for (int y = 0; y < small.height; ++y) {
    const float *r = ref.ptr<float>(y), *q = syn.ptr<float>(y), *w = weight.ptr<float>(y);
    float* out = gain.ptr<float>(y);
    for (int x = 0; x < small.width; ++x)
      out[x] = w[x] > 1e-3f ? std::clamp((r[x] + w[x]) / (q[x] + w[x]), 0.6f, 1.6f) - 1.f : 0.f;
  }
  cv::resize(gain, gain, mask.size(), 0, 0, cv::INTER_LINEAR);
  return gain;
}

LightingMatch MatchLighting(const cv::Mat& synthesized, const cv::Mat& target, const cv::Mat& mask,
                            double sigma) {
  LightingMatch m;
  cv::Mat ref_luma;
  cv::cvtColor(synthesized, m.luma, cv::COLOR_BGR2GRAY);
  cv::cvtColor(target, ref_luma, cv::COLOR_BGR2GRAY);
  m.gain = LumaGain(ref_luma, m.luma, mask, sigma);
  cv::Mat stats_mask;  // the mean colour away from the edge, where the mask is sure
  cv::erode(mask, stats_mask, cv::Mat(), {-1, -1}, 2);
  if (cv::countNonZero(stats_mask) == 0) stats_mask = mask;
  const cv::Scalar ref = cv::mean(target, stats_mask), syn = cv::mean(synthesized, stats_mask);
  auto luma = [](const cv::Scalar& bgr) {
    return 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2];
  };
  const double dy = luma(ref) - luma(syn);
  for (int c = 0; c < 3; ++c) m.shift[c] = static_cast<float>(ref[c] - syn[c] - dy);
  return m;
}

// One synthesized pixel at (x, y) of the ROI with the lighting match applied.
inline cv::Vec3b Lit(cv::Vec3b p, const LightingMatch& m, int x, int y) {
  const float add = m.gain.at<float>(y, x) * float(m.luma.at<uchar>(y, x));
  for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>(float(p[c]) + add + m.shift[c]);
  return p;
}

// The synthesized face with the lighting match applied, where the mask is set.
cv::Mat ApplyLighting(const cv::Mat& synthesized, const LightingMatch& m, const cv::Mat& mask) {
  cv::Mat out = synthesized.clone();
  for (int y = 0; y < out.rows; ++y) {
    const uchar* in = mask.ptr<uchar>(y);
    cv::Vec3b* p = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x)
      if (in[x]) p[x] = Lit(p[x], m, x, y);
  }
  return out;
}

}  // namespace

CompositeResult CompositeFace(cv::Mat& image, const SynthesizedFace& face, const Points& points,
                              const std::vector<int>& outline, const CompositeOptions& options,
                              double opacity) {
  CompositeResult result;
  if (face.roi.empty() || opacity <= 0) return result;
  const cv::Rect roi = face.roi & cv::Rect(0, 0, image.cols, image.rows);
  if (roi.empty()) return result;
  const cv::Rect local(roi.x - face.roi.x, roi.y - face.roi.y, roi.width, roi.height);
  cv::Mat mask;
  cv::bitwise_and(OutlineMask(points, outline, roi), face.mask(local), mask);
  // Alpha rises smoothly with the distance inside the mask's edge, reaching 1 at feather_px:
  // zero on and outside the edge, so nothing outside the mask changes.
  if (cv::countNonZero(mask) == 0) return result;
  float peak = 0;
  cv::Mat alpha = FeatherAlpha(mask, std::max(0, options.feather_px), &peak);
  if (peak <= 0) return result;  // too small to show
  cv::Mat synthesized = face.bgr(local);
  cv::Mat target = image(roi);
  const bool lit = options.color_correct;
  LightingMatch light;
  if (lit) {
    const cv::Rect box = cv::boundingRect(mask);
    const double sigma = std::max(3.0, options.color_sigma_frac * std::max(box.width, box.height));
    light = MatchLighting(synthesized, target, mask, sigma);
  }

  if (options.mode == BlendMode::kPoisson) {
    if (lit) synthesized = ApplyLighting(synthesized, light, mask);
    // seamlessClone needs the mask clear of the source's border: pad by a few pixels.
    const int pad = 3;
    cv::Mat src, m;
    cv::copyMakeBorder(synthesized, src, pad, pad, pad, pad, cv::BORDER_REPLICATE);
    cv::Mat clone_mask;
    cv::compare(alpha, 0, clone_mask, cv::CMP_GT);
    cv::copyMakeBorder(clone_mask, m, pad, pad, pad, pad, cv::BORDER_CONSTANT, 0);
    const cv::Rect box = cv::boundingRect(m);
    const cv::Point centre(roi.x - pad + box.x + box.width / 2,
                           roi.y - pad + box.y + box.height / 2);
    cv::Mat blended;
    cv::seamlessClone(src(box), image, m(box), centre, blended, cv::NORMAL_CLONE);
    // Keep only the mask's pixels from the blend (with the opacity), the rest as they were.
    alpha *= opacity;
    cv::Mat a3, out, b, t;
    cv::merge(std::vector<cv::Mat>{alpha, alpha, alpha}, a3);
    blended(roi).convertTo(b, CV_32FC3);
    target.convertTo(t, CV_32FC3);
    out = b.mul(a3) + t.mul(cv::Scalar::all(1.0) - a3);
    out.convertTo(target, CV_8UC3);
    result.roi = roi;
    result.alpha = alpha;
    return result;
  }

  if (opacity != 1) alpha *= opacity;
  // The lighting match (as ApplyLighting) and the blend in one pass.
  for (int y = 0; y < roi.height; ++y) {
    const float* a = alpha.ptr<float>(y);
    const cv::Vec3b* s = synthesized.ptr<cv::Vec3b>(y);
    cv::Vec3b* d = target.ptr<cv::Vec3b>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (a[x] <= 0.f) continue;  // outside the mask
      const cv::Vec3b p = lit ? Lit(s[x], light, x, y) : s[x];
      for (int c = 0; c < 3; ++c)
        d[x][c] = cv::saturate_cast<uchar>(a[x] * p[c] + (1.f - a[x]) * d[x][c]);
    }
  }
  result.roi = roi;
  result.alpha = alpha;
  return result;
}

}  // namespace retarget
