#include "stages/composite/blend.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <vector>

namespace retarget::composite {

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
  const float scale = float(f) / float(r), offset = 1.f / float(r);
  cv::Mat ramp(distance.size(), CV_32F);
  *peak = 0;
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

void ToFloats(const cv::v_uint8x16& v, cv::v_float32x4 (&f)[4]) {
  cv::v_uint16x8 half[2];
  cv::v_expand(v, half[0], half[1]);
  for (int h = 0; h < 2; ++h) {
    cv::v_uint32x4 quarter[2];
    cv::v_expand(half[h], quarter[0], quarter[1]);
    for (int q = 0; q < 2; ++q) f[2 * h + q] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(quarter[q]));
  }
}

cv::v_uint8x16 FromFloats(const cv::v_float32x4 (&f)[4]) {
  return cv::v_pack_u(cv::v_pack(cv::v_round(f[0]), cv::v_round(f[1])),
                      cv::v_pack(cv::v_round(f[2]), cv::v_round(f[3])));
}

bool PoissonClone(const cv::Mat& image, const cv::Mat& alpha, const cv::Rect& roi,
                  cv::Mat* synthesized) {
  // seamlessClone needs the mask clear of the source's border: pad by a few pixels.
  const int pad = 3;
  cv::Mat src, m;
  cv::copyMakeBorder(*synthesized, src, pad, pad, pad, pad, cv::BORDER_REPLICATE);
  cv::Mat clone_mask;
  cv::compare(alpha, 0, clone_mask, cv::CMP_GT);
  cv::copyMakeBorder(clone_mask, m, pad, pad, pad, pad, cv::BORDER_CONSTANT, 0);
  const cv::Rect box = cv::boundingRect(m);
  if (box.empty()) return false;
  const cv::Point centre(roi.x - pad + box.x + box.width / 2, roi.y - pad + box.y + box.height / 2);
  cv::Mat blended;
  cv::seamlessClone(src(box), image, m(box), centre, blended, cv::NORMAL_CLONE);
  *synthesized = blended(roi).clone();
  return true;
}

cv::v_uint8x16 Blend16(const cv::v_float32x4 (&a)[4], const cv::v_uint8x16& s,
                       const cv::v_uint8x16& d) {
  cv::v_float32x4 sf[4], df[4];
  ToFloats(s, sf);
  ToFloats(d, df);
  const cv::v_float32x4 one = cv::v_setall_f32(1.f);
  for (int q = 0; q < 4; ++q) sf[q] = a[q] * sf[q] + (one - a[q]) * df[q];
  return FromFloats(sf);
}

void BlendInto(cv::Mat& target, const cv::Mat& synthesized, const cv::Mat& alpha) {
  for (int y = 0; y < target.rows; ++y) {
    const float* a = alpha.ptr<float>(y);
    const uchar* s = synthesized.ptr<uchar>(y);
    uchar* d = target.ptr<uchar>(y);
    int x = 0;
    for (; x + 16 <= target.cols; x += 16) {
      const cv::v_float32x4 w[4] = {cv::v_load(a + x), cv::v_load(a + x + 4), cv::v_load(a + x + 8),
                                    cv::v_load(a + x + 12)};
      cv::v_uint8x16 sb, sg, sr, db, dg, dr;
      cv::v_load_deinterleave(s + 3 * x, sb, sg, sr);
      cv::v_load_deinterleave(d + 3 * x, db, dg, dr);
      cv::v_store_interleave(d + 3 * x, Blend16(w, sb, db), Blend16(w, sg, dg), Blend16(w, sr, dr));
    }
    for (; x < target.cols; ++x)
      for (int c = 0; c < 3; ++c)
        d[3 * x + c] = cv::saturate_cast<uchar>(a[x] * s[3 * x + c] + (1.f - a[x]) * d[3 * x + c]);
  }
}

cv::Mat WithHolesFilled(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> outer;
  cv::findContours(mask.clone(), outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled = cv::Mat::zeros(mask.size(), CV_8U);
  cv::drawContours(filled, outer, -1, 255, cv::FILLED);
  return filled | mask;
}

cv::Mat WithHolesPainted(const cv::Mat& bgr, const cv::Mat& holes) {
  cv::Mat painted;
  cv::inpaint(bgr, holes, painted, 3, cv::INPAINT_TELEA);
  return painted;
}

}  // namespace retarget::composite
