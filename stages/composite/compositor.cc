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

// Gaussian-weighted mean of a one-channel float image over `mask`. Low-frequency by
// definition, so it is computed on a copy scaled down until sigma is about 4 px: a large
// sigma at full size costs tens of milliseconds per frame.
cv::Mat MaskedLowPass(const cv::Mat& image, const cv::Mat& mask, double sigma) {
  const double factor = std::max(1.0, sigma / 4.0);
  const cv::Size small(std::max(1, cvRound(image.cols / factor)),
                       std::max(1, cvRound(image.rows / factor)));
  cv::Mat m, weighted, num, den;
  mask.convertTo(m, CV_32F, 1.0 / 255);
  weighted = image.mul(m);
  cv::resize(weighted, num, small, 0, 0, cv::INTER_AREA);
  cv::resize(m, den, small, 0, 0, cv::INTER_AREA);
  const double s = sigma / factor;
  cv::GaussianBlur(num, num, {0, 0}, s);
  cv::GaussianBlur(den, den, {0, 0}, s);
  cv::max(den, 1e-3, den);
  cv::Mat low = num / den;
  cv::resize(low, low, image.size(), 0, 0, cv::INTER_LINEAR);
  return low;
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
  const int r = std::max(0, options.feather_px);
  cv::Mat alpha;
  if (r > 0) {
    cv::Mat inside;
    cv::copyMakeBorder(mask, inside, 1, 1, 1, 1, cv::BORDER_CONSTANT,
                       0);  // the ROI edge is an edge
    cv::distanceTransform(inside, alpha, cv::DIST_L2, cv::DIST_MASK_5);
    alpha = alpha(cv::Rect(1, 1, mask.cols, mask.rows)).clone();
    alpha.forEach<float>([r](float& a, const int*) {
      const float t = std::min(1.f, std::max(0.f, (a - 1.f) / float(r)));
      a = t * t * (3.f - 2.f * t);  // smoothstep
    });
  } else {
    mask.convertTo(alpha, CV_32F, 1.0 / 255);
  }
  cv::Mat core;
  cv::compare(alpha, 0.999, core, cv::CMP_GE);
  if (cv::countNonZero(alpha > 0) == 0) return result;  // too small to show
  cv::Mat synthesized = face.bgr(local).clone();
  cv::Mat target = image(roi);

  if (options.color_correct) {
    // In Lab: lighting varies across a face, skin colour should not. Luminance follows the
    // reference locally (ratio of low-passed L, bounded); chroma moves by one shift, the
    // mean difference over the face, so no local colour blotches appear. 8-bit Lab is
    // exact enough here and much faster than float.
    cv::Mat stats_mask;
    cv::erode(mask, stats_mask, cv::Mat(), {-1, -1}, 2);
    if (cv::countNonZero(stats_mask) == 0) stats_mask = mask;
    cv::Mat syn_lab, ref_lab;
    cv::cvtColor(synthesized, syn_lab, cv::COLOR_BGR2Lab);
    cv::cvtColor(target, ref_lab, cv::COLOR_BGR2Lab);
    std::vector<cv::Mat> syn_ch, ref_ch;
    cv::split(syn_lab, syn_ch);
    cv::split(ref_lab, ref_ch);
    const cv::Rect box = cv::boundingRect(mask);
    const double sigma = std::max(3.0, options.color_sigma_frac * std::max(box.width, box.height));
    cv::Mat syn_l, ref_l;
    syn_ch[0].convertTo(syn_l, CV_32F);
    ref_ch[0].convertTo(ref_l, CV_32F);
    cv::Mat ratio =
        (MaskedLowPass(ref_l, mask, sigma) + 1.0) / (MaskedLowPass(syn_l, mask, sigma) + 1.0);
    cv::min(cv::max(ratio, 0.6), 1.6, ratio);
    syn_l = syn_l.mul(ratio);
    syn_l.convertTo(syn_ch[0], CV_8U);
    for (int c = 1; c < 3; ++c) {
      const double shift = cv::mean(ref_ch[c], stats_mask)[0] - cv::mean(syn_ch[c], stats_mask)[0];
      syn_ch[c].convertTo(syn_ch[c], CV_8U, 1.0, shift);
    }
    cv::merge(syn_ch, syn_lab);
    cv::cvtColor(syn_lab, synthesized, cv::COLOR_Lab2BGR);
  }

  if (options.mode == BlendMode::kPoisson) {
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

  alpha *= opacity;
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
