#include "stages/synthesize/texture_mapper.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "base/error.h"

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

TextureMapper::TextureMapper(std::vector<TexturePhoto> photos, std::vector<Triangle> triangles,
                             std::vector<int> layers)
    : photos_(std::move(photos)), triangles_(std::move(triangles)), layers_(std::move(layers)) {
  if (layers_.size() != triangles_.size()) layers_.assign(triangles_.size(), 1);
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
  const Points& surface = request.points;
  const Points& interior = request.interior_points.empty() ? surface : request.interior_points;
  if (!Finite(surface) || !Finite(interior)) return out;  // never warp with NaN
  auto target_of = [&](int t) -> const Points& { return layers_[t] == 0 ? interior : surface; };
  std::vector<cv::Point2f> as_float(surface.begin(), surface.end());
  as_float.insert(as_float.end(), interior.begin(), interior.end());
  const cv::Rect bounds = cv::boundingRect(as_float) + cv::Size(2, 2);
  out.roi = bounds & cv::Rect(cv::Point(0, 0), request.canvas);
  if (out.roi.empty()) return out;

  // Visible triangles: the inside layer first, then far to near.
  std::vector<int> order;
  for (size_t t = 0; t < triangles_.size(); ++t) {
    if (!request.cull || FrontFacing(target_of(int(t)), triangles_[t]))
      order.push_back(static_cast<int>(t));
    else
      ++out.culled;
  }
  auto depth_of = [&](int t) {
    if (request.depth.empty()) return 0.0;
    const Triangle& tri = triangles_[t];
    return request.depth[tri[0]] + request.depth[tri[1]] + request.depth[tri[2]];
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return layers_[a] != layers_[b] ? layers_[a] < layers_[b] : depth_of(a) > depth_of(b);
  });
  out.drawn = static_cast<int>(order.size());

  out.triangles = cv::Mat(out.roi.size(), CV_32S, cv::Scalar(-1));
  const cv::Point2d origin(out.roi.x, out.roi.y);
  for (int t : order) {
    cv::Point pts[3];
    for (int i = 0; i < 3; ++i) {
      const cv::Point2d p = (target_of(t)[triangles_[t][i]] - origin) * double(1 << kShift);
      pts[i] = cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    cv::fillConvexPoly(out.triangles, pts, 3, cv::Scalar(t), cv::LINE_8, kShift);
  }

  // Per source and triangle: the affine from canvas pixel to source pixel, and the weights
  // at its corners (zero where the source cannot give texture).
  const int n_sources = static_cast<int>(request.sources.size());
  const int n_tri = static_cast<int>(triangles_.size());
  std::vector<std::vector<cv::Matx23f>> affine(n_sources, std::vector<cv::Matx23f>(n_tri));
  std::vector<std::vector<cv::Vec3f>> corner(n_sources, std::vector<cv::Vec3f>(n_tri));
  std::vector<std::vector<bool>> gives(n_sources, std::vector<bool>(n_tri, false));
  for (int s = 0; s < n_sources; ++s) {
    const int photo = request.sources[s].photo;
    if (photo < 0 || photo >= static_cast<int>(photos_.size()))
      throw RunError("synthesize: source photo out of range");
    const Points& src = photos_[photo].points;
    for (int t : order) {
      if (request.cull && !front_[photo][t]) continue;
      if (!request.excluded.empty() && request.excluded[s][t]) continue;
      const Triangle& tri = triangles_[t];
      const Points& target = target_of(t);
      cv::Vec3f w;
      for (int i = 0; i < 3; ++i)
        w[i] = request.point_weights.empty() ? float(request.sources[s].weight)
                                             : request.point_weights[s][tri[i]];
      if (w[0] <= 0 && w[1] <= 0 && w[2] <= 0) continue;
      const cv::Point2f from[3] = {cv::Point2f(target[tri[0]] - origin),
                                   cv::Point2f(target[tri[1]] - origin),
                                   cv::Point2f(target[tri[2]] - origin)};
      const cv::Point2f to[3] = {cv::Point2f(src[tri[0]]), cv::Point2f(src[tri[1]]),
                                 cv::Point2f(src[tri[2]])};
      affine[s][t] = cv::Matx23f(cv::Mat(cv::getAffineTransform(from, to)));
      corner[s][t] = w;
      gives[s][t] = true;
    }
  }
  // Per triangle: canvas pixel -> its barycentric coordinates of corners 1 and 2.
  std::vector<cv::Matx23f> barycentric(n_tri);
  for (int t : order) {
    const Triangle& tri = triangles_[t];
    const Points& target = target_of(t);
    const cv::Point2f from[3] = {cv::Point2f(target[tri[0]] - origin),
                                 cv::Point2f(target[tri[1]] - origin),
                                 cv::Point2f(target[tri[2]] - origin)};
    const cv::Point2f unit[3] = {{0, 0}, {1, 0}, {0, 1}};
    barycentric[t] = cv::Matx23f(cv::Mat(cv::getAffineTransform(from, unit)));
  }

  // Per triangle, the opacity at its corners.
  std::vector<cv::Vec3f> alpha;
  if (!request.point_alpha.empty())
    for (const auto& tri : triangles_)
      alpha.emplace_back(request.point_alpha[tri[0]], request.point_alpha[tri[1]],
                         request.point_alpha[tri[2]]);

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
          if (t < 0 || !gives[s][t]) {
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
        const cv::Matx23f& bc = barycentric[t];
        const float b1 = bc(0, 0) * float(x) + bc(0, 1) * float(y) + bc(0, 2);
        const float b2 = bc(1, 0) * float(x) + bc(1, 1) * float(y) + bc(1, 2);
        float total = 0, b = 0, g = 0, r = 0;
        for (int s = 0; s < n_sources; ++s) {
          if (!gives[s][t]) continue;
          const cv::Vec3f& c = corner[s][t];
          const float w = std::max(0.f, c[0] + b1 * (c[1] - c[0]) + b2 * (c[2] - c[0]));
          const uchar* v = src[s] + 4 * x;
          b += w * v[0], g += w * v[1], r += w * v[2], total += w;
        }
        if (total <= 0) continue;  // no source gives texture here
        const float inv = 1.f / total;
        dst[3 * x] = static_cast<uchar>(b * inv + 0.5f);
        dst[3 * x + 1] = static_cast<uchar>(g * inv + 0.5f);
        dst[3 * x + 2] = static_cast<uchar>(r * inv + 0.5f);
        if (alpha.empty()) {
          m[x] = 255;
        } else {
          const cv::Vec3f& a = alpha[t];
          m[x] = cv::saturate_cast<uchar>(255.f * (a[0] + b1 * (a[1] - a[0]) + b2 * (a[2] - a[0])));
        }
      }
    }
  });
  return out;
}

}  // namespace retarget
