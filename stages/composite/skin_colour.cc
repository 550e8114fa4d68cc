#include "stages/composite/skin_colour.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace retarget::composite {

// How much darker than skin, against its lightness's spread, counts as far from it: over this
// share of the spreads that count (shading darkens skin more than it moves its chroma).
constexpr double kDarkShare = 1.5;

void RobustStats(const cv::Mat& lab, const cv::Mat& mask, cv::Vec3d* centre, cv::Vec3d* spread) {
  std::vector<float> values[3];
  const int step = lab.total() > 4000 ? 2 : 1;  // a sample is as good, and a quarter the cost
  for (int y = 0; y < lab.rows; y += step) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < lab.cols; x += step)
      if (m[x])
        for (int c = 0; c < 3; ++c) values[c].push_back(p[x][c]);
  }
  for (int c = 0; c < 3; ++c) {
    auto& v = values[c];
    if (v.empty()) {
      (*centre)[c] = 0, (*spread)[c] = 1;
      continue;
    }
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const float median = v[v.size() / 2];
    for (auto& x : v) x = std::abs(x - median);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    (*centre)[c] = median;
    (*spread)[c] = std::max(1.0, 1.4826 * v[v.size() / 2]);
  }
}

cv::Mat BgrToLab(const cv::Mat& bgr) {
  static const auto tables = [] {
    struct Tables {
      std::array<float, 256> linear;
      std::array<float, 4097> root;  // f(t) of CIELAB on t in [0, 1]
    } t;
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t.linear[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    for (int i = 0; i <= 4096; ++i) {
      const double v = i / 4096.0;
      t.root[i] = float(v > 0.008856 ? std::cbrt(v) : 7.787 * v + 16.0 / 116);
    }
    return t;
  }();
  auto f = [&](float v) {
    const float x = std::clamp(v, 0.f, 1.f) * 4096.f;
    const int i = std::min(4095, int(x));
    return tables.root[i] + (x - float(i)) * (tables.root[i + 1] - tables.root[i]);
  };
  cv::Mat lab(bgr.size(), CV_32FC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* o = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float b = tables.linear[p[x][0]], g = tables.linear[p[x][1]],
                  r = tables.linear[p[x][2]];
      const float fx = f((0.412453f * r + 0.357580f * g + 0.180423f * b) / 0.950456f);
      const float fy = f(0.212671f * r + 0.715160f * g + 0.072169f * b);
      const float fz = f((0.019334f * r + 0.119193f * g + 0.950227f * b) / 1.088754f);
      o[x] = {(116.f * fy - 16.f) * 2.55f, 500.f * (fx - fy) + 128.f, 200.f * (fy - fz) + 128.f};
    }
  }
  return lab;
}

cv::Mat LabToBgr(const cv::Mat& lab) {
  static const auto gamma = [] {
    std::array<float, 4097> t;
    for (int i = 0; i <= 4096; ++i) {
      const double c = i / 4096.0;
      t[i] = float(255.0 * (c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055));
    }
    return t;
  }();
  auto encoded = [&](float v) {
    const float x = std::clamp(v, 0.f, 1.f) * 4096.f;
    const int i = std::min(4095, int(x));
    return gamma[i] + (x - float(i)) * (gamma[i + 1] - gamma[i]);
  };
  auto inverse_f = [](float f) { return f > 6.f / 29 ? f * f * f : (f - 16.f / 116) / 7.787f; };
  cv::Mat bgr(lab.size(), CV_32FC3);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = bgr.ptr<cv::Vec3f>(y);
    for (int x = 0; x < lab.cols; ++x) {
      const float fy = (p[x][0] / 2.55f + 16.f) / 116.f;
      const float fx = fy + (p[x][1] - 128.f) / 500.f, fz = fy - (p[x][2] - 128.f) / 200.f;
      const float X = 0.950456f * inverse_f(fx), Y = inverse_f(fy), Z = 1.088754f * inverse_f(fz);
      o[x] = {encoded(0.055648f * X - 0.204043f * Y + 1.057311f * Z),
              encoded(-0.969256f * X + 1.875991f * Y + 0.041556f * Z),
              encoded(3.240479f * X - 1.53715f * Y - 0.498535f * Z)};
    }
  }
  return bgr;
}

double SkinDistance(const cv::Vec3f& p, const SkinColour& skin) {
  const cv::Vec3d &centre = skin.centre, &spread = skin.spread;
  const double da = (p[1] - centre[1]) / spread[1], db = (p[2] - centre[2]) / spread[2];
  const double dark = (centre[0] - p[0]) / spread[0];
  return std::max(std::sqrt(da * da + db * db), dark / kDarkShare);
}

}  // namespace retarget::composite
