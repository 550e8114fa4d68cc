#include "stages/synthesize/iris_painter.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "base/statistics.h"
#include "face/iris.h"

namespace retarget {
namespace {

// Photos' irises less sure than this are left as they are (and not drawn from).
constexpr double kSureIris = 0.4;
// How far the iris may be drawn from the eye's middle, in eye widths: past this it would
// leave the opening.
constexpr double kMaxAlong = 0.3, kMaxAcross = 0.2;
// The white filled in out to this share past the iris's radius (its dark rim, its shadow).
constexpr double kFillBeyond = 1.25;
constexpr int kLidShift = 3;  // sub-pixel bits of the lids' polygon
// The iris's radius over the eye's width, as people have it.
constexpr double kMinShare = 0.19, kMaxShare = 0.24, kTypicalShare = 0.21;

// The eye's outline as the lids curve: Catmull-Rom through corner, lid, lid, corner, above
// and below (the six points alone cut the corners of a round iris).
std::vector<cv::Point2d> LidCurve(const Points& c) {
  const int upper[4] = {0, 1, 2, 3}, lower[4] = {3, 4, 5, 0};
  std::vector<cv::Point2d> out;
  for (const int* lid : {upper, lower})
    for (int seg = 0; seg < 3; ++seg) {
      const cv::Point2d p1 = c[lid[seg]], p2 = c[lid[seg + 1]];
      const cv::Point2d p0 = seg > 0 ? c[lid[seg - 1]] : p1 + (p1 - p2) * 0.0;
      const cv::Point2d p3 = seg < 2 ? c[lid[seg + 2]] : p2;
      for (int i = 0; i < 6; ++i) {
        const double t = i / 6.0, t2 = t * t, t3 = t2 * t;
        out.push_back(0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                             (-p0 + 3 * p1 - 3 * p2 + p3) * t3));
      }
    }
  return out;
}

// The opening inside the lids, 8-bit with soft edges, over `size` with `origin` at (0, 0).
cv::Mat OpeningMask(const Points& contour, cv::Size size, cv::Point2d origin) {
  std::vector<cv::Point> poly;
  for (const auto& p : LidCurve(contour))
    poly.emplace_back(int(std::lround((p.x - origin.x) * (1 << kLidShift))),
                      int(std::lround((p.y - origin.y) * (1 << kLidShift))));
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255, cv::LINE_AA, kLidShift);
  return mask;
}

// The white filled in over the iris: each row across the disc from the nearest white on
// either side (the white's shading runs along the eye), or its mean where a side has none.
void FillWhite(cv::Mat& image, const Points& contour, const Iris& iris) {
  const double reach = kFillBeyond * iris.radius;
  cv::Rect box(cv::Point(int(std::floor(iris.centre.x - reach)) - 1,
                         int(std::floor(iris.centre.y - reach)) - 1),
               cv::Point(int(std::ceil(iris.centre.x + reach)) + 2,
                         int(std::ceil(iris.centre.y + reach)) + 2));
  const cv::Rect2d eye = KnownBounds(contour);
  box |= cv::Rect(int(eye.x) - 1, int(eye.y) - 1, int(eye.width) + 3, int(eye.height) + 3);
  box &= cv::Rect(0, 0, image.cols, image.rows);
  if (box.empty()) return;
  const cv::Mat opening = OpeningMask(contour, box.size(), cv::Point2d(box.tl()));
  auto in_disc = [&](int x, int y) {
    return cv::norm(cv::Point2d(x + box.x, y + box.y) - iris.centre) < reach;
  };
  cv::Vec3d white(0, 0, 0);
  int n = 0;
  for (int y = 0; y < box.height; ++y)
    for (int x = 0; x < box.width; ++x)
      if (opening.at<uchar>(y, x) > 200 && !in_disc(x, y))
        white += cv::Vec3d(image.at<cv::Vec3b>(y + box.y, x + box.x)), ++n;
  if (n > 0)
    white *= 1.0 / n;
  else
    white = {200, 200, 200};
  for (int y = 0; y < box.height; ++y) {
    cv::Vec3b* row = image.ptr<cv::Vec3b>(y + box.y) + box.x;
    for (int x = 0; x < box.width; ++x) {
      if (!opening.at<uchar>(y, x) || !in_disc(x, y)) continue;
      int l = x, r = x;
      while (l >= 0 && (in_disc(l, y) || opening.at<uchar>(y, l) < 200)) --l;
      while (r < box.width && (in_disc(r, y) || opening.at<uchar>(y, r) < 200)) ++r;
      const bool has_l = l >= 0 && opening.at<uchar>(y, l) >= 200;
      const bool has_r = r < box.width && opening.at<uchar>(y, r) >= 200;
      cv::Vec3d v = white;
      if (has_l && has_r) {
        const double t = double(x - l) / double(r - l);
        v = (1 - t) * cv::Vec3d(row[l]) + t * cv::Vec3d(row[r]);
      } else if (has_l) {
        v = cv::Vec3d(row[l]);
      } else if (has_r) {
        v = cv::Vec3d(row[r]);
      }
      const double a = opening.at<uchar>(y, x) / 255.0;
      row[x] = cv::Vec3b(cv::saturate_cast<uchar>(a * v[0] + (1 - a) * row[x][0]),
                         cv::saturate_cast<uchar>(a * v[1] + (1 - a) * row[x][1]),
                         cv::saturate_cast<uchar>(a * v[2] + (1 - a) * row[x][2]));
    }
  }
}

// The iris cut out as a round sprite (BGRA): where the lids cover it, the disc mirrored top
// to bottom (an iris is round and much the same across), else its ring's mean colour.
cv::Mat Sprite(const cv::Mat& image, const Points& contour, const Iris& iris) {
  const int half = int(std::ceil(iris.radius)) + 2;
  const cv::Size size(2 * half + 1, 2 * half + 1);
  const cv::Point2d origin = iris.centre - cv::Point2d(half, half);
  cv::Mat patch;
  cv::getRectSubPix(image, size, iris.centre, patch);
  const cv::Mat seen = OpeningMask(contour, size, origin);
  cv::Mat sprite(size, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  // Ring means, for pixels neither seen nor mirrored.
  std::vector<cv::Vec3d> ring(half + 2, cv::Vec3d(0, 0, 0));
  std::vector<int> count(half + 2, 0);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (seen.at<uchar>(y, x) > 200) {
        const int r = int(std::lround(std::hypot(x - half, y - half)));
        if (r <= half) ring[r] += cv::Vec3d(patch.at<cv::Vec3b>(y, x)), ++count[r];
      }
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double d = std::hypot(x - half, y - half);
      const double a = std::clamp(iris.radius + 0.5 - d, 0.0, 1.0);
      if (a <= 0) continue;
      const int my = 2 * half - y;
      cv::Vec3d c;
      if (seen.at<uchar>(y, x) > 200)
        c = patch.at<cv::Vec3b>(y, x);
      else if (seen.at<uchar>(my, x) > 200)
        c = patch.at<cv::Vec3b>(my, x);
      else {
        int r = std::min(int(std::lround(d)), half);
        while (r > 0 && count[r] == 0) --r;
        c = count[r] ? ring[r] * (1.0 / count[r]) : cv::Vec3d(60, 60, 60);
      }
      sprite.at<cv::Vec4b>(y, x) =
          cv::Vec4b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                    cv::saturate_cast<uchar>(c[2]), cv::saturate_cast<uchar>(255 * a));
    }
  return sprite;
}

}  // namespace

IrisPainter::IrisPainter(std::vector<TexturePhoto>* photos, const FaceLayout& layout,
                         const std::vector<std::array<cv::Point2d, 2>>& given)
    : layout_(layout), photos_(photos->size()) {
  if (!layout_.has_features()) return;
  std::array<cv::Point2d, 2> sum{};
  std::array<double, 2> weight{};
  // Found first, then one radius for all: a light iris's edge is faint beside its pupil's,
  // whose edge a photo's reading may take instead, and an iris is the same size in every
  // photo of a person (over the eye's width, about 0.2).
  std::vector<std::array<Iris, 2>> found(photos->size());
  std::vector<double> shares;
  for (size_t i = 0; i < photos->size(); ++i) {
    cv::Mat gray;
    cv::cvtColor((*photos)[i].image, gray, cv::COLOR_BGR2GRAY);
    for (int e = 0; e < 2; ++e) {
      const Points eye = PickPoints((*photos)[i].points, layout_.eyes[e]);
      found[i][e] = LocateIris(gray, eye);
      if (i < given.size() && IsKnown(given[i][e])) {  // the rig's word over the finding
        found[i][e].centre = given[i][e];
        found[i][e].confidence = 1;
        if (!(found[i][e].radius > 0))
          found[i][e].radius = kTypicalShare * cv::norm(eye[3] - eye[0]);
      }
      if (found[i][e].found() && found[i][e].confidence >= kSureIris)
        shares.push_back(found[i][e].radius / cv::norm(eye[3] - eye[0]));
    }
  }
  if (shares.empty()) return;
  radius_share_ = std::clamp(Median(shares), kMinShare, kMaxShare);
  for (size_t i = 0; i < photos->size(); ++i) {
    TexturePhoto& photo = (*photos)[i];
    cv::Mat cleaned;
    for (int e = 0; e < 2; ++e) {
      const Points eye = PickPoints(photo.points, layout_.eyes[e]);
      Iris iris = found[i][e];
      if (!iris.found() || iris.confidence < kSureIris) continue;
      iris.radius = radius_share_ * cv::norm(eye[3] - eye[0]);
      PhotoIris& p = photos_[i][e];
      p.found = true;
      p.sprite = Sprite(photo.image, eye, iris);
      p.sprite_radius = iris.radius;
      if (cleaned.empty()) cleaned = photo.image.clone();
      FillWhite(cleaned, eye, iris);
      sum[e] += iris.confidence * GazeInEye(iris.centre, eye);
      weight[e] += iris.confidence;
    }
    if (!cleaned.empty()) photo.image = cleaned;
  }
  for (int e = 0; e < 2; ++e) {
    // An eye no photo shows well looks where the other does.
    const int from = weight[e] > 0 ? e : 1 - e;
    if (weight[from] > 0) rest_[e] = sum[from] * (1.0 / weight[from]);
    active_ |= weight[e] > 0;
  }
}

void IrisPainter::Paint(SynthesizedFace* face, const Points& lids, const Points& placement,
                        cv::Point2d shift, const std::vector<BlendSource>& sources) const {
  if (!active_ || face->roi.empty()) return;
  for (int e = 0; e < 2; ++e) {
    // The sources' irises by their weights (each the eye's own, else the other's), so that
    // the iris changes with the blend as smoothly as the rest of the face.
    std::vector<std::pair<const PhotoIris*, double>> irises;
    double total = 0;
    for (const auto& s : sources)
      for (int from : {e, 1 - e})
        if (photos_[s.photo][from].found) {
          if (s.weight > 0) irises.emplace_back(&photos_[s.photo][from], s.weight);
          total += std::max(0.0, s.weight);
          break;
        }
    if (irises.empty() || total <= 0) continue;
    const Points eye = PickPoints(placement, layout_.eyes[e]);
    const Points drawn = PickPoints(lids, layout_.eyes[e]);
    if (CountKnown(eye) != 6 || CountKnown(drawn) != 6) continue;
    cv::Point2d middle(0, 0);
    for (const auto& p : eye) middle += GazeInEye(p, eye) * (1.0 / 6);
    cv::Point2d g = rest_[e] + shift;
    g.x = std::clamp(g.x, middle.x - kMaxAlong, middle.x + kMaxAlong);
    g.y = std::clamp(g.y, middle.y - kMaxAcross, middle.y + kMaxAcross);
    const cv::Point2d centre = PointInEye(g, eye) - cv::Point2d(face->roi.tl());
    const double radius = radius_share_ * cv::norm(eye[3] - eye[0]);
    // Nothing to draw for an eye of no width, or one that lies off the face (damaged points).
    const cv::Size size = face->bgr.size();
    if (!IsKnown(centre) || !(radius >= 1) || radius > size.width + size.height ||
        centre.x < -radius || centre.y < -radius || centre.x > size.width + radius ||
        centre.y > size.height + radius)
      continue;
    const cv::Rect box = cv::Rect(cv::Point(int(std::floor(centre.x - radius)) - 1,
                                            int(std::floor(centre.y - radius)) - 1),
                                  cv::Point(int(std::ceil(centre.x + radius)) + 2,
                                            int(std::ceil(centre.y + radius)) + 2)) &
                         cv::Rect(0, 0, face->bgr.cols, face->bgr.rows);
    if (box.empty()) continue;
    // The weighed irises over the box: colour times cover, and cover.
    cv::Mat colour = cv::Mat::zeros(box.size(), CV_32FC3),
            cover = cv::Mat::zeros(box.size(), CV_32F);
    for (const auto& [iris, weight] : irises) {
      const double scale = iris->sprite_radius / radius;  // face px -> sprite px
      const cv::Point2d middle_px((iris->sprite.cols - 1) / 2.0, (iris->sprite.rows - 1) / 2.0);
      cv::Mat sample_x(box.size(), CV_32F), sample_y(box.size(), CV_32F);
      for (int y = 0; y < box.height; ++y)
        for (int x = 0; x < box.width; ++x) {
          sample_x.at<float>(y, x) = float((x + box.x - centre.x) * scale + middle_px.x);
          sample_y.at<float>(y, x) = float((y + box.y - centre.y) * scale + middle_px.y);
        }
      cv::Mat sprite;
      cv::remap(iris->sprite, sprite, sample_x, sample_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                cv::Scalar(0, 0, 0, 0));
      const float w = float(weight / total);
      for (int y = 0; y < box.height; ++y)
        for (int x = 0; x < box.width; ++x) {
          const cv::Vec4b& v = sprite.at<cv::Vec4b>(y, x);
          const float a = w * v[3] / 255.f;
          colour.at<cv::Vec3f>(y, x) += a * cv::Vec3f(v[0], v[1], v[2]);
          cover.at<float>(y, x) += a;
        }
    }
    Points local = drawn;
    for (auto& p : local) p -= cv::Point2d(face->roi.tl());
    const cv::Mat opening = OpeningMask(local, box.size(), cv::Point2d(box.tl()));
    for (int y = 0; y < box.height; ++y) {
      cv::Vec3b* out = face->bgr.ptr<cv::Vec3b>(y + box.y) + box.x;
      for (int x = 0; x < box.width; ++x) {
        const float c = cover.at<float>(y, x);
        const float a = std::min(1.f, c) * opening.at<uchar>(y, x) / 255.f;
        if (a <= 0) continue;
        const cv::Vec3f v = colour.at<cv::Vec3f>(y, x) * (1.f / c);
        for (int ch = 0; ch < 3; ++ch)
          out[x][ch] = cv::saturate_cast<uchar>(a * v[ch] + (1 - a) * out[x][ch]);
      }
    }
  }
}

}  // namespace retarget
