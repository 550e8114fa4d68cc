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

// Gaussian-weighted mean of a one-channel float image over `mask`.
cv::Mat MaskedLowPass(const cv::Mat& image, const cv::Mat& mask, double sigma) {
  cv::Mat m, num, den;
  mask.convertTo(m, CV_32F, 1.0 / 255);
  cv::GaussianBlur(image.mul(m), num, {0, 0}, sigma);
  cv::GaussianBlur(m, den, {0, 0}, sigma);
  cv::max(den, 1e-3, den);
  return num / den;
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
  const int r = std::max(0, options.feather_px);
  cv::Mat core;
  if (r > 0) {
    cv::erode(mask, core, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  } else {
    core = mask;
  }
  if (cv::countNonZero(core) == 0) return result;  // too small to show
  cv::Mat synthesized = face.bgr(local).clone();
  cv::Mat target = image(roi);

  if (options.color_correct) {
    // In Lab: lighting varies across a face, skin colour should not. Luminance follows the
    // reference locally (ratio of low-passed L, bounded); chroma moves by one shift, the
    // mean difference over the face, so no local colour blotches appear.
    cv::Mat core_for_stats;
    cv::erode(mask, core_for_stats, cv::Mat(), {-1, -1}, 2);
    if (cv::countNonZero(core_for_stats) == 0) core_for_stats = mask;
    cv::Mat syn_f, ref_f, syn_lab, ref_lab;
    synthesized.convertTo(syn_f, CV_32FC3, 1.0 / 255);
    target.convertTo(ref_f, CV_32FC3, 1.0 / 255);
    cv::cvtColor(syn_f, syn_lab, cv::COLOR_BGR2Lab);
    cv::cvtColor(ref_f, ref_lab, cv::COLOR_BGR2Lab);
    std::vector<cv::Mat> syn_ch, ref_ch;
    cv::split(syn_lab, syn_ch);
    cv::split(ref_lab, ref_ch);
    const cv::Rect box = cv::boundingRect(mask);
    const double sigma = std::max(3.0, options.color_sigma_frac * std::max(box.width, box.height));
    const cv::Mat low_ref = MaskedLowPass(ref_ch[0], mask, sigma);
    const cv::Mat low_syn = MaskedLowPass(syn_ch[0], mask, sigma);
    cv::Mat ratio = (low_ref + 1.0) / (low_syn + 1.0);
    cv::min(cv::max(ratio, 0.6), 1.6, ratio);
    syn_ch[0] = syn_ch[0].mul(ratio);
    for (int c = 1; c < 3; ++c)
      syn_ch[c] += cv::mean(ref_ch[c], core_for_stats)[0] - cv::mean(syn_ch[c], core_for_stats)[0];
    cv::merge(syn_ch, syn_lab);
    cv::cvtColor(syn_lab, syn_f, cv::COLOR_Lab2BGR);
    syn_f.convertTo(synthesized, CV_8UC3, 255.0);
  }

  if (options.mode == BlendMode::kPoisson) {
    // seamlessClone needs the mask clear of the source's border: pad by a few pixels.
    const int pad = 3;
    cv::Mat src, m;
    cv::copyMakeBorder(synthesized, src, pad, pad, pad, pad, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(core, m, pad, pad, pad, pad, cv::BORDER_CONSTANT, 0);
    const cv::Rect box = cv::boundingRect(m);
    const cv::Point centre(roi.x - pad + box.x + box.width / 2,
                           roi.y - pad + box.y + box.height / 2);
    cv::Mat blended;
    cv::seamlessClone(src(box), image, m(box), centre, blended, cv::NORMAL_CLONE);
    // Keep only the mask's pixels from the blend (with the opacity), the rest as they were.
    cv::Mat alpha;
    core.convertTo(alpha, CV_32F, opacity / 255.0);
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

  cv::Mat alpha;
  core.convertTo(alpha, CV_32F, 1.0 / 255);
  if (r > 0) cv::GaussianBlur(alpha, alpha, {2 * r + 1, 2 * r + 1}, r / 2.0);
  alpha *= opacity;
  alpha.setTo(0, mask == 0);  // nothing leaks past the mask
  for (int y = 0; y < roi.height; ++y) {
    const float* a = alpha.ptr<float>(y);
    const cv::Vec3b* s = synthesized.ptr<cv::Vec3b>(y);
    cv::Vec3b* d = target.ptr<cv::Vec3b>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (a[x] <= 0.f) continue;
      for (int c = 0; c < 3; ++c)
        d[x][c] = cv::saturate_cast<uchar>(a[x] * s[x][c] + (1.f - a[x]) * d[x][c]);
    }
  }
  result.roi = roi;
  result.alpha = alpha;
  return result;
}

}  // namespace retarget
