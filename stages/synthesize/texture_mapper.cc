#include "stages/synthesize/texture_mapper.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "pipeline/error.h"

namespace retarget {
namespace {

constexpr int kShift = 4;  // fractional bits for rasterization
constexpr double kMinArea = 1e-3;

bool FrontFacing(const Points& p, const Triangle& t) { return SignedArea(p, t) < -kMinArea; }

bool Finite(const Points& p) {
  for (const auto& q : p)
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) return false;
  return true;
}

}  // namespace

TextureMapper::TextureMapper(std::vector<TexturePhoto> photos, std::vector<Triangle> triangles)
    : photos_(std::move(photos)), triangles_(std::move(triangles)) {
  for (auto& photo : photos_) {
    // Four channels: cv::remap's vector code samples BGRA much faster than BGR.
    if (photo.image.channels() == 3) cv::cvtColor(photo.image, photo.image, cv::COLOR_BGR2BGRA);
    std::vector<bool> front;
    for (const auto& t : triangles_) front.push_back(FrontFacing(photo.points, t));
    front_.push_back(std::move(front));
  }
}

SynthesizedFace TextureMapper::Synthesize(const FaceRequest& request) const {
  SynthesizedFace out;
  const Points& target = request.points;
  if (!Finite(target)) return out;  // never warp with NaN
  std::vector<cv::Point2f> as_float(target.begin(), target.end());
  const cv::Rect bounds = cv::boundingRect(as_float) + cv::Size(2, 2);
  out.roi = bounds & cv::Rect(cv::Point(0, 0), request.canvas);
  if (out.roi.empty()) return out;

  // Visible triangles, far to near.
  std::vector<int> order;
  for (size_t t = 0; t < triangles_.size(); ++t) {
    if (!request.cull || FrontFacing(target, triangles_[t]))
      order.push_back(static_cast<int>(t));
    else
      ++out.culled;
  }
  auto depth_of = [&](int t) {
    if (request.depth.empty()) return 0.0;
    const Triangle& tri = triangles_[t];
    return request.depth[tri[0]] + request.depth[tri[1]] + request.depth[tri[2]];
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return depth_of(a) > depth_of(b); });
  out.drawn = static_cast<int>(order.size());

  out.triangles = cv::Mat(out.roi.size(), CV_32S, cv::Scalar(-1));
  const cv::Point2d origin(out.roi.x, out.roi.y);
  for (int t : order) {
    cv::Point pts[3];
    for (int i = 0; i < 3; ++i) {
      const cv::Point2d p = (target[triangles_[t][i]] - origin) * double(1 << kShift);
      pts[i] = cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    cv::fillConvexPoly(out.triangles, pts, 3, cv::Scalar(t), cv::LINE_8, kShift);
  }

  // Per source: the affine from canvas pixel to source pixel of each triangle, and its weight.
  const int n_sources = static_cast<int>(request.sources.size());
  const int n_tri = static_cast<int>(triangles_.size());
  std::vector<std::vector<cv::Matx23f>> affine(n_sources, std::vector<cv::Matx23f>(n_tri));
  std::vector<std::vector<float>> weight(n_sources, std::vector<float>(n_tri, 0.f));
  for (int s = 0; s < n_sources; ++s) {
    const int photo = request.sources[s].photo;
    if (photo < 0 || photo >= static_cast<int>(photos_.size()))
      throw RunError("synthesize: source photo out of range");
    const Points& src = photos_[photo].points;
    for (int t : order) {
      if (request.cull && !front_[photo][t]) continue;
      const Triangle& tri = triangles_[t];
      const cv::Point2f from[3] = {cv::Point2f(target[tri[0]] - origin),
                                   cv::Point2f(target[tri[1]] - origin),
                                   cv::Point2f(target[tri[2]] - origin)};
      const cv::Point2f to[3] = {cv::Point2f(src[tri[0]]), cv::Point2f(src[tri[1]]),
                                 cv::Point2f(src[tri[2]])};
      affine[s][t] = cv::Matx23f(cv::Mat(cv::getAffineTransform(from, to)));
      weight[s][t] = static_cast<float>(request.sources[s].weight);
    }
  }

  // Maps, remaps and the weighted sum, row by row in parallel. The maps are built in
  // OpenCV's fixed-point form (integer position + 1/32 sub-pixel index), which cv::remap
  // uses as they are instead of converting float maps on every call.
  constexpr int kBits = cv::INTER_BITS, kTab = cv::INTER_TAB_SIZE;
  const cv::Size size = out.roi.size();
  std::vector<cv::Mat> map_xy(n_sources), map_frac(n_sources), warped(n_sources);
  for (int s = 0; s < n_sources; ++s) {
    map_xy[s].create(size, CV_16SC2);
    map_frac[s].create(size, CV_16UC1);
  }
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const int* tri = out.triangles.ptr<int>(y);
      for (int s = 0; s < n_sources; ++s) {
        short* xy = map_xy[s].ptr<short>(y);
        ushort* frac = map_frac[s].ptr<ushort>(y);
        // Source coordinates in 1/32 pixel, stepped along the row while the triangle stays
        // the same. Rig points lie inside their images, so a triangle's coordinates stay
        // within a pixel of it (rasterization reaches just past edges): no clamping needed,
        // and BORDER_REPLICATE covers that pixel.
        int current = -2;
        float u = 0, v = 0, du = 0, dv = 0;
        for (int x = 0; x < size.width; ++x) {
          const int t = tri[x];
          if (t < 0 || weight[s][t] == 0.f) {
            xy[2 * x] = xy[2 * x + 1] = 0;
            frac[x] = 0;
            current = -2;
            continue;
          }
          if (t != current) {
            const cv::Matx23f& a = affine[s][t];
            u = (a(0, 0) * float(x) + a(0, 1) * float(y) + a(0, 2)) * kTab;
            v = (a(1, 0) * float(x) + a(1, 1) * float(y) + a(1, 2)) * kTab;
            du = a(0, 0) * kTab, dv = a(1, 0) * kTab;
            current = t;
          }
          const int iu = cvRound(u), iv = cvRound(v);
          u += du, v += dv;
          xy[2 * x] = static_cast<short>(iu >> kBits);
          xy[2 * x + 1] = static_cast<short>(iv >> kBits);
          frac[x] = static_cast<ushort>((iv & (kTab - 1)) * kTab + (iu & (kTab - 1)));
        }
      }
    }
  });
  for (int s = 0; s < n_sources; ++s)
    cv::remap(photos_[request.sources[s].photo].image, warped[s], map_xy[s], map_frac[s],
              cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  // Integer weights (1/4096) per source and triangle.
  std::vector<std::vector<int>> iweight(n_sources, std::vector<int>(n_tri, 0));
  for (int s = 0; s < n_sources; ++s)
    for (int t = 0; t < n_tri; ++t)
      iweight[s][t] = static_cast<int>(std::lround(weight[s][t] * 4096.f));
  // Each triangle's total weight d, and for dividing by it a multiplier: with m = 2^40 / d + 1,
  // (n * m) >> 40 is exactly n / d for n <= 255.5 d whenever 255.5 d^2 < 2^40 (d < 65,600;
  // the weights sum to about 1, so d is about 4096). Three integer divisions a pixel cost
  // more than the rest of the blend.
  std::vector<int> totals(n_tri, 0);
  std::vector<uint64_t> inverse(n_tri, 0);  // 0: divide
  for (int t = 0; t < n_tri; ++t) {
    for (int s = 0; s < n_sources; ++s) totals[t] += iweight[s][t];
    if (totals[t] > 0 && totals[t] < 65600)
      inverse[t] = (uint64_t{1} << 40) / uint64_t(totals[t]) + 1;
  }
  out.bgr = cv::Mat::zeros(size, CV_8UC3);
  out.mask = cv::Mat::zeros(size, CV_8U);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    std::vector<const uchar*> src(n_sources);
    for (int y = rows.start; y < rows.end; ++y) {
      const int* tri = out.triangles.ptr<int>(y);
      uchar* dst = out.bgr.ptr<uchar>(y);
      uchar* m = out.mask.ptr<uchar>(y);
      for (int s = 0; s < n_sources; ++s) src[s] = warped[s].ptr<uchar>(y);
      for (int x = 0; x < size.width; ++x) {
        const int t = tri[x];
        if (t < 0) continue;
        const int total = totals[t];
        if (total <= 0) continue;  // turned away in every source: no texture
        int b = 0, g = 0, r = 0;
        for (int s = 0; s < n_sources; ++s) {
          const int w = iweight[s][t];
          if (w == 0) continue;
          const uchar* v = src[s] + 4 * x;
          b += w * v[0], g += w * v[1], r += w * v[2];
        }
        const int half = total / 2;
        if (const uint64_t inv = inverse[t]) {
          dst[3 * x] = static_cast<uchar>((uint64_t(b + half) * inv) >> 40);
          dst[3 * x + 1] = static_cast<uchar>((uint64_t(g + half) * inv) >> 40);
          dst[3 * x + 2] = static_cast<uchar>((uint64_t(r + half) * inv) >> 40);
        } else {
          dst[3 * x] = static_cast<uchar>((b + half) / total);
          dst[3 * x + 1] = static_cast<uchar>((g + half) / total);
          dst[3 * x + 2] = static_cast<uchar>((r + half) / total);
        }
        m[x] = 255;
      }
    }
  });
  return out;
}

}  // namespace retarget
