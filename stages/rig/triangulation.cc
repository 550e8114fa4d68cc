#include "stages/rig/triangulation.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "base/error.h"

namespace retarget {

bool AllIn(const Triangle& t, const std::vector<int>& polygon) {
  for (int i = 0; i < 3; ++i)
    if (std::find(polygon.begin(), polygon.end(), t[i]) == polygon.end()) return false;
  return true;
}

bool InOpening(const Triangle& t, const FaceLayout& layout) {
  return layout.has_features() &&
         (AllIn(t, layout.eyes[0]) || AllIn(t, layout.eyes[1]) || AllIn(t, layout.inner_lips));
}

double SignedArea(const Points& p, const Triangle& t) {
  const cv::Point2d a = p[t[0]], b = p[t[1]], c = p[t[2]];
  return 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
}

namespace {

// The 2-D cross product.
double Cross(cv::Point2d u, cv::Point2d v) { return u.x * v.y - u.y * v.x; }

// The smallest root of c0 + c1 s + c2 s^2 in (0, reach], or reach when there is none (c0 > 0).
double FirstRootUpTo(double c0, double c1, double c2, double reach) {
  double first = reach;
  const auto take = [&](double s) {
    if (s > 0 && s < first) first = s;
  };
  if (std::abs(c2) < 1e-12 * (std::abs(c0) + std::abs(c1))) {
    if (c1 < 0) take(-c0 / c1);
    return first;
  }
  const double d = c1 * c1 - 4 * c2 * c0;
  if (d < 0) return first;
  const double r = std::sqrt(d);
  take((-c1 - r) / (2 * c2));
  take((-c1 + r) / (2 * c2));
  return first;
}

}  // namespace

double FoldingShare(const Points& rest, const Points& motion, const std::vector<Triangle>& mesh,
                    double least, double reach) {
  double share = reach;
  for (const Triangle& t : mesh) {
    const double area = SignedArea(rest, t);
    if (std::abs(area) <= 1.0) continue;
    // Twice the signed area along the way: cross(u0 + s u1, v0 + s v1).
    const cv::Point2d u0 = rest[t[1]] - rest[t[0]], v0 = rest[t[2]] - rest[t[0]];
    const cv::Point2d u1 = motion[t[1]] - motion[t[0]], v1 = motion[t[2]] - motion[t[0]];
    const double a0 = 2 * area;
    // (area(s) / area - least), with area(0) / area = 1.
    const double c1 = (Cross(u0, v1) + Cross(u1, v0)) / a0, c2 = Cross(u1, v1) / a0;
    share = std::min(share, FirstRootUpTo(1 - least, c1, c2, reach));
  }
  return share;
}

double MeshCoverage(const Points& points, const std::vector<Triangle>& mesh, int* known) {
  double area = 0, x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  int count = 0;
  for (const Triangle& t : mesh) {
    if (!IsKnown(points[t[0]]) || !IsKnown(points[t[1]]) || !IsKnown(points[t[2]])) continue;
    area += SignedArea(points, t);
    ++count;
    for (int i = 0; i < 3; ++i) {
      const cv::Point2d& q = points[t[i]];
      x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x),
      y1 = std::max(y1, q.y);
    }
  }
  if (known) *known = count;
  const double box = (x1 - x0) * (y1 - y0);
  return box > 0 ? area / box : 0.0;
}

Points MeanShape(const std::vector<Points>& views) {
  if (views.empty()) return {};
  const size_t n = views[0].size();
  const double count = static_cast<double>(n);
  auto centred = [n, count](const Points& v, cv::Point2d* centre, double* size) {
    cv::Point2d c(0, 0);
    for (const auto& p : v) c += p;
    c *= 1.0 / count;
    double s = 0;
    for (size_t k = 0; k < n; ++k) s += (v[k] - c).dot(v[k] - c);
    *centre = c;
    *size = std::sqrt(s / count);
    return c;
  };
  cv::Point2d ref_centre;
  double ref_size = 1;
  centred(views[0], &ref_centre, &ref_size);
  Points mean(n, cv::Point2d(0, 0));
  for (const auto& v : views) {
    cv::Point2d c;
    double s = 1;
    centred(v, &c, &s);
    // Rotation aligning v to views[0] (2-D Procrustes), then scale and translation.
    double num = 0, den = 0;
    for (size_t k = 0; k < n; ++k) {
      const cv::Point2d a = (v[k] - c) * (1.0 / s),
                        b = (views[0][k] - ref_centre) * (1.0 / ref_size);
      num += a.x * b.y - a.y * b.x;
      den += a.x * b.x + a.y * b.y;
    }
    const double angle = std::atan2(num, den), ca = std::cos(angle), sa = std::sin(angle);
    for (size_t k = 0; k < n; ++k) {
      const cv::Point2d a = (v[k] - c) * (1.0 / s);
      mean[k] += cv::Point2d(ca * a.x - sa * a.y, sa * a.x + ca * a.y) * ref_size + ref_centre;
    }
  }
  for (auto& p : mean) p *= 1.0 / static_cast<double>(views.size());
  return mean;
}

namespace {

double SmallestAngleDeg(const Points& p, const Triangle& t) {
  double smallest = 180;
  for (int i = 0; i < 3; ++i) {
    const cv::Point2d a = p[t[i]], b = p[t[(i + 1) % 3]], c = p[t[(i + 2) % 3]];
    const cv::Point2d u = b - a, v = c - a;
    const double nu = cv::norm(u), nv = cv::norm(v);
    if (nu == 0 || nv == 0) return 0;
    smallest =
        std::min(smallest, std::acos(std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0)) * 180 / M_PI);
  }
  return smallest;
}

bool InsidePolygon(const Points& p, const std::vector<int>& polygon, cv::Point2d q) {
  std::vector<cv::Point2f> poly;
  for (int i : polygon) poly.emplace_back(static_cast<float>(p[i].x), static_cast<float>(p[i].y));
  return cv::pointPolygonTest(poly, cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)),
                              false) >= 0;
}

}  // namespace

Points WithMouthOpen(const Points& shape, const std::vector<std::pair<int, int>>& lip_pairs,
                     int upper_outer, int lower_outer) {
  Points out = shape;
  if (lip_pairs.empty()) return out;
  const cv::Point2d down = shape[lower_outer] - shape[upper_outer];
  const double height = cv::norm(down);
  if (height <= 0) return out;
  const cv::Point2d unit = down * (1.0 / height);
  const double gap = 0.35 * height;
  for (const auto& [upper, lower] : lip_pairs) {
    const double apart = (shape[lower] - shape[upper]).dot(unit);
    if (apart >= gap) continue;
    const cv::Point2d mid = 0.5 * (shape[upper] + shape[lower]);
    out[upper] = mid - unit * (gap / 2);
    out[lower] = mid + unit * (gap / 2);
  }
  return out;
}

std::vector<Triangle> WithMouthMesh(const std::vector<Triangle>& mesh, const FaceLayout& layout,
                                    const Points& shape) {
  std::vector<bool> lips(shape.size(), false);
  for (int k : layout.outer_lips) lips[k] = true;
  for (int k : layout.inner_lips) lips[k] = true;
  std::vector<Triangle> out;
  double sign = 0;
  for (const auto& t : mesh) {
    if (lips[t[0]] && lips[t[1]] && lips[t[2]]) continue;
    out.push_back(t);
    sign += SignedArea(shape, t);
  }
  for (const auto& m : layout.mouth_mesh) {
    Triangle t(m[0], m[1], m[2]);
    if ((SignedArea(shape, t) > 0) != (sign > 0)) std::swap(t[1], t[2]);
    out.push_back(t);
  }
  return out;
}

std::vector<int> Ibug68Outline() {
  std::vector<int> outline;
  for (int i = 0; i <= 16; ++i) outline.push_back(i);
  for (int i = 26; i >= 17; --i) outline.push_back(i);
  return outline;
}

std::vector<Triangle> AutoTriangles(const Points& shape, const std::vector<int>& outline,
                                    double min_border_angle_deg) {
  cv::Rect2d box = cv::boundingRect(std::vector<cv::Point2f>(shape.begin(), shape.end()));
  const double margin = std::max(box.width, box.height) + 10;
  cv::Subdiv2D subdiv(cv::Rect(static_cast<int>(box.x - margin), static_cast<int>(box.y - margin),
                               static_cast<int>(box.width + 3 * margin),
                               static_cast<int>(box.height + 3 * margin)));
  std::map<int, int> vertex_to_point;
  for (size_t k = 0; k < shape.size(); ++k) {
    const int vertex =
        subdiv.insert(cv::Point2f(static_cast<float>(shape[k].x), static_cast<float>(shape[k].y)));
    vertex_to_point.emplace(vertex, static_cast<int>(k));  // a duplicate point keeps the first
  }
  std::vector<cv::Vec6f> list;
  subdiv.getTriangleList(list);
  std::vector<Triangle> mesh;
  for (const auto& t : list) {
    Triangle tri;
    bool real = true;
    for (int i = 0; i < 3; ++i) {
      int edge = 0, vertex = 0;
      const int located = subdiv.locate(cv::Point2f(t[2 * i], t[2 * i + 1]), edge, vertex);
      auto it = vertex_to_point.find(vertex);
      if (located != cv::Subdiv2D::PTLOC_VERTEX || it == vertex_to_point.end()) {
        real = false;
        break;
      }
      tri[i] = it->second;
    }
    if (!real || std::abs(SignedArea(shape, tri)) < 1e-9) continue;
    if (SignedArea(shape, tri) > 0) std::swap(tri[1], tri[2]);  // one orientation for all
    if (!outline.empty()) {
      const cv::Point2d centroid = (shape[tri[0]] + shape[tri[1]] + shape[tri[2]]) * (1.0 / 3);
      if (!InsidePolygon(shape, outline, centroid)) continue;
    }
    mesh.push_back(tri);
  }
  // Peel slivers off the border: a triangle with an edge no other triangle shares.
  for (bool changed = true; changed;) {
    changed = false;
    std::map<std::pair<int, int>, int> edges;
    for (const auto& t : mesh)
      for (int i = 0; i < 3; ++i) ++edges[std::minmax(t[i], t[(i + 1) % 3])];
    for (size_t j = 0; j < mesh.size(); ++j) {
      const Triangle& t = mesh[j];
      bool border = false;
      for (int i = 0; i < 3; ++i) border |= edges[std::minmax(t[i], t[(i + 1) % 3])] == 1;
      if (border && SmallestAngleDeg(shape, t) < min_border_angle_deg) {
        mesh.erase(mesh.begin() + static_cast<long>(j));
        changed = true;
        break;
      }
    }
  }
  return mesh;
}

std::vector<Triangle> ParseTriangles(const std::string& text, const std::string& name, int n_points,
                                     std::vector<int>* lines) {
  if (lines) lines->clear();
  std::vector<Triangle> mesh;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::vector<long> v;
    std::string token;
    while (fields >> token) {
      char* end = nullptr;
      const long x = std::strtol(token.c_str(), &end, 10);
      if (*end != '\0')
        throw RunError(fmt::format("{}: line {}: '{}' is not a point index", name, line_no, token));
      v.push_back(x);
    }
    if (v.empty()) continue;
    if (v.size() != 3)
      throw RunError(
          fmt::format("{}: line {}: expected three point indices 'i j k'", name, line_no));
    for (long x : v)
      if (x < 0 || x >= n_points)
        throw RunError(fmt::format("{}: line {}: point {} does not exist (the rig has {} points)",
                                   name, line_no, x, n_points));
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2])
      throw RunError(
          fmt::format("{}: line {}: a triangle needs three different points", name, line_no));
    mesh.emplace_back(static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2]));
    if (lines) lines->push_back(line_no);
    if (mesh.size() > 100000) throw RunError(name + ": too many triangles");
  }
  if (mesh.empty()) throw RunError(name + ": no triangles");
  return mesh;
}

std::vector<std::string> CheckTriangles(const Points& shape, const std::vector<Triangle>& mesh,
                                        double min_area) {
  int negative = 0;
  for (const auto& t : mesh) negative += SignedArea(shape, t) < 0;
  const bool majority_negative = 2 * negative >= static_cast<int>(mesh.size());
  std::vector<std::string> problems;
  for (size_t j = 0; j < mesh.size(); ++j) {
    const Triangle& t = mesh[j];
    const double area = SignedArea(shape, t);
    const std::string id = fmt::format("triangle {} ({} {} {})", j, t[0], t[1], t[2]);
    if (std::abs(area) < min_area)
      problems.push_back(id + ": degenerate (no area)");
    else if ((area < 0) != majority_negative)
      problems.push_back(id + ": inverted (its points go round the other way)");
  }
  return problems;
}

MeshOrientation OrientTriangles(const Points& mean, const std::vector<Points>& photos,
                                std::vector<Triangle>* mesh, double min_area) {
  MeshOrientation result;
  for (size_t j = 0; j < mesh->size(); ++j) {
    Triangle& t = (*mesh)[j];
    const double area = SignedArea(mean, t);
    if (std::abs(area) < min_area) {
      result.degenerate.push_back(static_cast<int>(j));
      continue;
    }
    if (area > 0) std::swap(t[1], t[2]);
    std::vector<int> reversed;
    for (size_t i = 0; i < photos.size(); ++i)
      if (SignedArea(photos[i], t) > min_area) reversed.push_back(static_cast<int>(i));
    if (!photos.empty() && 2 * reversed.size() > photos.size())
      result.folded.emplace_back(static_cast<int>(j), std::move(reversed));
  }
  return result;
}

}  // namespace retarget
