#include "stages/synthesize/texture_mapper.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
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

// The points each triangle is drawn at: the inside layer (0) at the interior points.
struct Targets {
  const Points& surface;
  const Points& interior;
  const std::vector<int>& layers;
  const Points& Of(int t) const { return layers[t] == 0 ? interior : surface; }
};

// A triangle's corners at the target, relative to the face's box.
std::array<cv::Point2f, 3> CornersAt(const Points& target, const Triangle& tri,
                                     cv::Point2d origin) {
  return {cv::Point2f(target[tri[0]] - origin), cv::Point2f(target[tri[1]] - origin),
          cv::Point2f(target[tri[2]] - origin)};
}

// Visible triangles: the inside layer first, then far to near.
std::vector<int> DrawOrder(const std::vector<Triangle>& triangles, const Targets& targets,
                           const FaceRequest& request, int* culled) {
  std::vector<int> order;
  for (size_t t = 0; t < triangles.size(); ++t) {
    if (!request.cull || FrontFacing(targets.Of(int(t)), triangles[t]))
      order.push_back(static_cast<int>(t));
    else
      ++*culled;
  }
  auto depth_of = [&](int t) {
    if (request.depth.empty()) return 0.0;
    const Triangle& tri = triangles[t];
    return request.depth[tri[0]] + request.depth[tri[1]] + request.depth[tri[2]];
  };
  const std::vector<int>& layers = targets.layers;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return layers[a] != layers[b] ? layers[a] < layers[b] : depth_of(a) > depth_of(b);
  });
  return order;
}

// Each pixel of the face's box: the triangle drawn there (the last in `order`), or -1.
cv::Mat RasterizeTriangles(cv::Size size, cv::Point2d origin,
                           const std::vector<Triangle>& triangles, const Targets& targets,
                           const std::vector<int>& order) {
  cv::Mat ids(size, CV_32S, cv::Scalar(-1));
  for (int t : order) {
    cv::Point pts[3];
    for (int i = 0; i < 3; ++i) {
      const cv::Point2d p = (targets.Of(t)[triangles[t][i]] - origin) * double(1 << kShift);
      pts[i] = cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    cv::fillConvexPoly(ids, pts, 3, cv::Scalar(t), cv::LINE_8, kShift);
  }
  return ids;
}

// Per source and triangle: the affine from canvas pixel to source pixel, and the weights at
// its corners (`gives` false where the source cannot give texture).
struct SourceWarps {
  std::vector<std::vector<cv::Matx23f>> affine;
  std::vector<std::vector<cv::Vec3f>> corner;
  std::vector<std::vector<bool>> gives;
};

SourceWarps WarpsOfSources(const FaceRequest& request, const std::vector<TexturePhoto>& photos,
                           const std::vector<std::vector<bool>>& front,
                           const std::vector<Triangle>& triangles, const Targets& targets,
                           const std::vector<int>& order, cv::Point2d origin) {
  const size_t n_sources = request.sources.size(), n_tri = triangles.size();
  SourceWarps w{std::vector<std::vector<cv::Matx23f>>(n_sources, std::vector<cv::Matx23f>(n_tri)),
                std::vector<std::vector<cv::Vec3f>>(n_sources, std::vector<cv::Vec3f>(n_tri)),
                std::vector<std::vector<bool>>(n_sources, std::vector<bool>(n_tri, false))};
  for (size_t s = 0; s < n_sources; ++s) {
    const int photo = request.sources[s].photo;
    if (photo < 0 || photo >= static_cast<int>(photos.size()))
      throw RunError("synthesize: source photo out of range");
    const Points& src = photos[photo].points;
    for (int t : order) {
      if (request.cull && !front[photo][t]) continue;
      const float share = request.shares.empty() ? 1.f : request.shares[s][t];
      if (share <= 0) continue;
      const Triangle& tri = triangles[t];
      cv::Vec3f corner;
      for (int i = 0; i < 3; ++i)
        corner[i] = share * (request.point_weights.empty() ? float(request.sources[s].weight)
                                                           : request.point_weights[s][tri[i]]);
      if (corner[0] <= 0 && corner[1] <= 0 && corner[2] <= 0) continue;
      const auto from = CornersAt(targets.Of(t), tri, origin);
      const cv::Point2f to[3] = {cv::Point2f(src[tri[0]]), cv::Point2f(src[tri[1]]),
                                 cv::Point2f(src[tri[2]])};
      w.affine[s][t] = cv::Matx23f(cv::Mat(cv::getAffineTransform(from.data(), to)));
      w.corner[s][t] = corner;
      w.gives[s][t] = true;
    }
  }
  return w;
}

// Per triangle: canvas pixel -> its barycentric coordinates of corners 1 and 2.
std::vector<cv::Matx23f> Barycentrics(const std::vector<Triangle>& triangles,
                                      const Targets& targets, const std::vector<int>& order,
                                      cv::Point2d origin) {
  std::vector<cv::Matx23f> barycentric(triangles.size());
  for (int t : order) {
    const auto from = CornersAt(targets.Of(t), triangles[t], origin);
    const cv::Point2f unit[3] = {{0, 0}, {1, 0}, {0, 1}};
    barycentric[t] = cv::Matx23f(cv::Mat(cv::getAffineTransform(from.data(), unit)));
  }
  return barycentric;
}

// Calls run(x0, x1, t) for each stretch of row `ids` drawn by one triangle t (-1: none).
template <class Run>
void ForEachRun(const int* ids, int cols, Run&& run) {
  for (int x0 = 0; x0 < cols;) {
    const int t = ids[x0];
    int x1 = x0 + 1;
    while (x1 < cols && ids[x1] == t) ++x1;
    run(x0, x1, t);
    x0 = x1;
  }
}

// Each source's remap maps over the box, in OpenCV's fixed-point form (integer position +
// 1/32 sub-pixel index), which cv::remap uses as they are instead of converting float maps
// on every call.
void RemapMaps(const cv::Mat& ids, const SourceWarps& warps, std::vector<cv::Mat>* map_xy,
               std::vector<cv::Mat>* map_frac) {
  constexpr int kBits = cv::INTER_BITS, kTab = cv::INTER_TAB_SIZE;
  const size_t n_sources = warps.gives.size();
  map_xy->resize(n_sources), map_frac->resize(n_sources);
  for (size_t s = 0; s < n_sources; ++s) {
    (*map_xy)[s].create(ids.size(), CV_16SC2);
    (*map_frac)[s].create(ids.size(), CV_16UC1);
  }
  cv::parallel_for_(cv::Range(0, ids.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      for (size_t s = 0; s < n_sources; ++s) {
        short* xy = (*map_xy)[s].ptr<short>(y);
        ushort* frac = (*map_frac)[s].ptr<ushort>(y);
        // Source coordinates in 1/32 pixel, stepped along each triangle's stretch of the
        // row. Rig points lie inside their images, so a triangle's coordinates stay within
        // a pixel of it (rasterization reaches just past edges): no clamping needed, and
        // BORDER_REPLICATE covers that pixel.
        ForEachRun(ids.ptr<int>(y), ids.cols, [&](int x0, int x1, int t) {
          if (t < 0 || !warps.gives[s][t]) {
            std::fill(xy + 2 * x0, xy + 2 * x1, short(0));
            std::fill(frac + x0, frac + x1, ushort(0));
            return;
          }
          const cv::Matx23f& a = warps.affine[s][t];
          float u = (a(0, 0) * float(x0) + a(0, 1) * float(y) + a(0, 2)) * kTab;
          float v = (a(1, 0) * float(x0) + a(1, 1) * float(y) + a(1, 2)) * kTab;
          const float du = a(0, 0) * kTab, dv = a(1, 0) * kTab;
          for (int x = x0; x < x1; ++x) {
            const int iu = cvRound(u), iv = cvRound(v);
            u += du, v += dv;
            xy[2 * x] = static_cast<short>(iu >> kBits);
            xy[2 * x + 1] = static_cast<short>(iv >> kBits);
            frac[x] = static_cast<ushort>((iv & (kTab - 1)) * kTab + (iu & (kTab - 1)));
          }
        });
      }
    }
  });
}

// BlendSources' pixels x .. x + 3 of row y, inside one triangle: the same arithmetic as one
// pixel at a time, lane by lane (so the same result to the bit). `src`: the giving sources'
// rows (BGRA), `corner`: their weights at the triangle's corners, `a`: its opacity there or
// null.
void BlendFour(int x, int y, const cv::Matx23f& bc, const std::vector<const uchar*>& src,
               const std::vector<const cv::Vec3f*>& corner, const cv::Vec3f* a, uchar* dst,
               uchar* m) {
  using cv::v_float32x4;
  const v_float32x4 xs(float(x), float(x + 1), float(x + 2), float(x + 3));
  const v_float32x4 b1 = cv::v_setall_f32(bc(0, 0)) * xs + cv::v_setall_f32(bc(0, 1) * float(y)) +
                         cv::v_setall_f32(bc(0, 2));
  const v_float32x4 b2 = cv::v_setall_f32(bc(1, 0)) * xs + cv::v_setall_f32(bc(1, 1) * float(y)) +
                         cv::v_setall_f32(bc(1, 2));
  const v_float32x4 zero = cv::v_setzero_f32();
  v_float32x4 total = zero, b = zero, g = zero, r = zero;
  const cv::v_uint32x4 byte = cv::v_setall_u32(0xff);
  for (size_t k = 0; k < src.size(); ++k) {
    const cv::Vec3f& c = *corner[k];
    const v_float32x4 w =
        cv::v_max(zero, cv::v_setall_f32(c[0]) + b1 * cv::v_setall_f32(c[1] - c[0]) +
                            b2 * cv::v_setall_f32(c[2] - c[0]));
    const cv::v_uint32x4 bgra = cv::v_load(reinterpret_cast<const unsigned*>(src[k] + 4 * x));
    auto channel = [&](int shift) {
      return cv::v_cvt_f32(cv::v_reinterpret_as_s32((bgra >> shift) & byte));
    };
    b = b + w * channel(0), g = g + w * channel(8), r = r + w * channel(16);
    total = total + w;
  }
  const v_float32x4 inv = cv::v_setall_f32(1.f) / total, half = cv::v_setall_f32(0.5f);
  int ob[4], og[4], orr[4], om[4], given[4];
  cv::v_store(ob, cv::v_trunc(b * inv + half));
  cv::v_store(og, cv::v_trunc(g * inv + half));
  cv::v_store(orr, cv::v_trunc(r * inv + half));
  cv::v_store(given, cv::v_reinterpret_as_s32(total > zero));
  if (a) {
    const cv::Vec3f& o = *a;
    cv::v_store(om, cv::v_round(cv::v_setall_f32(255.f) *
                                (cv::v_setall_f32(o[0]) + b1 * cv::v_setall_f32(o[1] - o[0]) +
                                 b2 * cv::v_setall_f32(o[2] - o[0]))));
  }
  for (int i = 0; i < 4; ++i) {
    if (!given[i]) continue;  // every weight is 0 here
    uchar* d = dst + 3 * (x + i);
    d[0] = static_cast<uchar>(ob[i]), d[1] = static_cast<uchar>(og[i]);
    d[2] = static_cast<uchar>(orr[i]);
    m[x + i] = a ? cv::saturate_cast<uchar>(om[i]) : 255;
  }
}

// The warped sources' weighted sum per pixel, and the face's opacity there (`alpha`: per
// triangle at its corners; empty: opaque).
void BlendSources(const cv::Mat& ids, const std::vector<cv::Mat>& warped, const SourceWarps& warps,
                  const std::vector<cv::Matx23f>& barycentric, const std::vector<cv::Vec3f>& alpha,
                  cv::Mat* bgr, cv::Mat* mask) {
  const size_t n_sources = warped.size();
  *bgr = cv::Mat::zeros(ids.size(), CV_8UC3);
  *mask = cv::Mat::zeros(ids.size(), CV_8U);
  cv::parallel_for_(cv::Range(0, ids.rows), [&](const cv::Range& rows) {
    std::vector<const uchar*> src;
    std::vector<const cv::Vec3f*> corner;
    for (int y = rows.start; y < rows.end; ++y) {
      uchar* dst = bgr->ptr<uchar>(y);
      uchar* m = mask->ptr<uchar>(y);
      ForEachRun(ids.ptr<int>(y), ids.cols, [&](int x0, int x1, int t) {
        if (t < 0) return;
        // The sources that give texture to this triangle, and their weights at its corners.
        src.clear(), corner.clear();
        for (size_t s = 0; s < n_sources; ++s)
          if (warps.gives[s][t])
            src.push_back(warped[s].ptr<uchar>(y)), corner.push_back(&warps.corner[s][t]);
        if (src.empty()) return;  // no source gives texture here
        const cv::Matx23f& bc = barycentric[t];
        const cv::Vec3f* a = alpha.empty() ? nullptr : &alpha[t];
        int x = x0;
        for (; x + 4 <= x1; x += 4) BlendFour(x, y, bc, src, corner, a, dst, m);
        for (; x < x1; ++x) {
          const float b1 = bc(0, 0) * float(x) + bc(0, 1) * float(y) + bc(0, 2);
          const float b2 = bc(1, 0) * float(x) + bc(1, 1) * float(y) + bc(1, 2);
          float total = 0, b = 0, g = 0, r = 0;
          for (size_t k = 0; k < src.size(); ++k) {
            const cv::Vec3f& c = *corner[k];
            const float w = std::max(0.f, c[0] + b1 * (c[1] - c[0]) + b2 * (c[2] - c[0]));
            const uchar* v = src[k] + 4 * x;
            b += w * v[0], g += w * v[1], r += w * v[2], total += w;
          }
          if (total <= 0) continue;  // every weight is 0 here
          const float inv = 1.f / total;
          dst[3 * x] = static_cast<uchar>(b * inv + 0.5f);
          dst[3 * x + 1] = static_cast<uchar>(g * inv + 0.5f);
          dst[3 * x + 2] = static_cast<uchar>(r * inv + 0.5f);
          m[x] = a ? cv::saturate_cast<uchar>(
                         255.f * ((*a)[0] + b1 * ((*a)[1] - (*a)[0]) + b2 * ((*a)[2] - (*a)[0])))
                   : 255;
        }
      });
    }
  });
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
  const Targets targets{surface, interior, layers_};
  std::vector<cv::Point2f> as_float(surface.begin(), surface.end());
  as_float.insert(as_float.end(), interior.begin(), interior.end());
  const cv::Rect bounds = cv::boundingRect(as_float) + cv::Size(2, 2);
  out.roi = bounds & cv::Rect(cv::Point(0, 0), request.canvas);
  if (out.roi.empty()) return out;

  const std::vector<int> order = DrawOrder(triangles_, targets, request, &out.culled);
  out.drawn = static_cast<int>(order.size());
  const cv::Point2d origin(out.roi.x, out.roi.y);
  out.triangles = RasterizeTriangles(out.roi.size(), origin, triangles_, targets, order);
  const SourceWarps warps =
      WarpsOfSources(request, photos_, front_, triangles_, targets, order, origin);
  const std::vector<cv::Matx23f> barycentric = Barycentrics(triangles_, targets, order, origin);
  std::vector<cv::Vec3f> alpha;  // per triangle, the opacity at its corners
  if (!request.point_alpha.empty())
    for (const auto& tri : triangles_)
      alpha.emplace_back(request.point_alpha[tri[0]], request.point_alpha[tri[1]],
                         request.point_alpha[tri[2]]);

  std::vector<cv::Mat> map_xy, map_frac, warped(request.sources.size());
  RemapMaps(out.triangles, warps, &map_xy, &map_frac);
  for (size_t s = 0; s < warped.size(); ++s)
    cv::remap(photos_[request.sources[s].photo].image, warped[s], map_xy[s], map_frac[s],
              cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  BlendSources(out.triangles, warped, warps, barycentric, alpha, &out.bgr, &out.mask);
  return out;
}

}  // namespace retarget
