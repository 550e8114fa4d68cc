#include "stages/composite/glasses.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "base/statistics.h"
#include "stages/composite/face_masks.h"

namespace retarget::composite {

namespace {

// Where a lens's rim is looked for about an eye, in the eye's widths (its corners apart)
// from its centre: out to this ellipse (along the eye, across it; large round lenses reach
// about 1.2 and 1.0)...
constexpr double kReachAlong = 1.6, kReachAcross = 1.4;
// ...from past the eye and its lashes (the skin mask's surround; semi-axes).
constexpr double kInnerAlong = 0.5 * kSurroundAlong, kInnerAcross = 0.5 * kSurroundAcross;
// The brows along their points (a share of the eyes' distance wide) are left out: their
// hairs are thin and dark.
constexpr double kBrowWidth = 0.3;
// A frame is thinner than this share of the eyes' distance (at least 3 px): what a closing
// (or an opening) of this size fills is a thin line.
constexpr double kThinMost = 0.05;
// A line departs from the skin around it by this many spreads of that departure over the
// search area (the skin's own texture and noise), and by at least this many 8-bit levels;
// and is followed on (hysteresis) while it departs by kFollowSpreads, and kFollowShare of
// that least.
constexpr double kRimSpreads = 6, kLeastRimContrast = 10;
constexpr double kFollowSpreads = 3.5, kFollowShare = 0.6;
// Rays about each eye; a ray counts where this share of it is seen (in the face, not a brow).
constexpr int kRays = 48;
// Rays meeting a line count toward a ring in runs of at least this many (30 degrees).
constexpr int kLeastRun = kRays / 12;
// A side's rays lie within 45 degrees of its direction; it is judged on at least this many.
constexpr double kSideCos = 0.7071;
constexpr int kLeastSideRays = 3;
// How far (normalised radius) a ray's line may lie from the ring's radius: a rectangular
// lens's corners lie further out than its sides.
constexpr double kRingSpread = 0.15;
constexpr double kRaySeen = 0.4;
// The ring share (the lesser eye's) up to which there are no glasses, and from which there
// are. On the shared real clips without glasses every frame's share is 0; with thin metal
// rims, half the frames reach 0.33, and followed over frames it lies between 0.20 and 0.67.
constexpr double kNoGlasses = 0.05, kGlasses = 0.2;
// How far about the frames (a share of the eyes' distance) what departs from skin is their
// edge, not cover: the colour rule's cover grows and blurs by about as much.
constexpr double kHalo = 0.07;
// Pieces of line smaller than this share of an eye's width squared are specks, not a frame.
constexpr double kLeastPiece = 0.02;

struct EyeFrame {
  cv::Point2d centre, along, across;  // roi coordinates; unit axes
  double width = 0;
  cv::Point2d inward, down;  // toward the other eye; down the face (unit)
};

EyeFrame EyeFrameOf(const Points& p, const std::vector<int>& eye, const cv::Rect& roi) {
  EyeFrame e;
  const cv::Point2d at(roi.x, roi.y);
  e.centre = Centroid(p, eye) - at;
  const cv::Point2d axis = p[eye[3]] - p[eye[0]];
  e.width = cv::norm(axis);
  e.along = axis * (1.0 / std::max(1e-9, e.width));
  e.across = {-e.along.y, e.along.x};
  return e;
}

// The point at normalised radius `rho` along angle `theta` of the eye's search ellipse.
cv::Point2d OnRay(const EyeFrame& e, double theta, double rho) {
  return e.centre + e.along * (rho * kReachAlong * e.width * std::cos(theta)) +
         e.across * (rho * kReachAcross * e.width * std::sin(theta));
}

// Where the inner ellipse (past the eye) lies along the same ray, as a normalised radius.
double InnerRho(double theta) {
  const double c = std::cos(theta) * kReachAlong / kInnerAlong;
  const double s = std::sin(theta) * kReachAcross / kInnerAcross;
  return 1.0 / std::sqrt(c * c + s * s);
}

void FillEllipse(cv::Mat& mask, const EyeFrame& e, double along, double across, int value) {
  const double angle = std::atan2(e.along.y, e.along.x) * 180 / M_PI;
  cv::ellipse(mask,
              cv::RotatedRect(e.centre, cv::Size2d(2 * along * e.width, 2 * across * e.width),
                              float(angle)),
              value, -1);
}

// A disc just wider than a frame's line.
cv::Mat ThinKernel(double unit) {
  const int k = std::max(3, 2 * int(std::lround(0.5 * kThinMost * unit)) + 1);
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
}

// `mask` without what is as wide as a disc just wider than a line (where lines followed
// into skin texture merge into patches).
cv::Mat OnlyThin(const cv::Mat& mask, double unit) {
  cv::Mat wide;
  cv::morphologyEx(mask, wide, cv::MORPH_OPEN, ThinKernel(unit));
  return mask & ~wide;
}

// How far each pixel departs from the skin around it as a thin line, darker or lighter:
// the larger of the black-hat and the top-hat of its grey.
cv::Mat ThinLines(const cv::Mat& bgr, double unit) {
  cv::Mat grey, dark, light;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat kernel = ThinKernel(unit);
  cv::morphologyEx(grey, dark, cv::MORPH_BLACKHAT, kernel);
  cv::morphologyEx(grey, light, cv::MORPH_TOPHAT, kernel);
  return cv::max(dark, light);
}

// The levels past which a thin line is a frame's (`strong`) and followed on (`weak`): the
// lines' median over `where` and that many of their robust spreads above it.
struct RimLevels {
  double strong = 255, weak = 255;
};
RimLevels RimLevelsOf(const cv::Mat& lines, const cv::Mat& where) {
  std::vector<uchar> v;
  for (int y = 0; y < lines.rows; ++y) {
    const uchar* l = lines.ptr<uchar>(y);
    const uchar* m = where.ptr<uchar>(y);
    for (int x = 0; x < lines.cols; ++x)
      if (m[x]) v.push_back(l[x]);
  }
  if (v.empty()) return {};
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double median = v[v.size() / 2];
  for (auto& x : v) x = uchar(std::abs(int(x) - int(median)));
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double spread = std::max(1.0, 1.4826 * v[v.size() / 2]);
  return {std::max(kLeastRimContrast, median + kRimSpreads * spread),
          std::max(kFollowShare * kLeastRimContrast, median + kFollowSpreads * spread)};
}

// Per ray of a circle: whether it lies in a run of at least kLeastRun consecutive rays that
// meet.
std::vector<bool> InLongRuns(const std::vector<bool>& meets) {
  const int n = int(meets.size());
  if (std::all_of(meets.begin(), meets.end(), [](bool m) { return m; })) return meets;
  std::vector<bool> in(n, false);
  int start = 0;  // after a ray that does not meet, so that no run wraps unseen
  while (meets[start]) ++start;
  std::vector<int> run;
  for (int k = 1; k <= n; ++k) {
    const int r = (start + k) % n;
    if (meets[r]) {
      run.push_back(r);
      continue;
    }
    if (int(run.size()) >= kLeastRun)
      for (int m : run) in[m] = true;
    run.clear();
  }
  return in;
}

// The share of the rays about `e` that meet a line (`rims`) near one radius, going round, as a
// lens's rim does all round; and that radius (normalised; NaN when none meets one). A ray counts
// where it is seen (`seen`: in the face, not a brow) about that radius. The share is the second
// best side's.
std::pair<double, double> RingAbout(const EyeFrame& e, const cv::Mat& rims, const cv::Mat& seen) {
  const cv::Rect inside(0, 0, rims.cols, rims.rows);
  struct Ray {
    std::vector<double> radii;  // the samples', normalised
    std::vector<bool> seen, line;
    std::vector<double> lines;  // the radii of the samples on a line
  };
  std::vector<Ray> rays(kRays);
  for (int r = 0; r < kRays; ++r) {
    const double theta = 2 * M_PI * r / kRays, from = InnerRho(theta);
    const double length = cv::norm(OnRay(e, theta, 1.0) - OnRay(e, theta, from));
    const int steps = std::max(2, int(std::ceil(2 * length)));
    Ray& ray = rays[r];
    for (int i = 0; i <= steps; ++i) {
      const double rho = from + (1.0 - from) * i / steps;
      const cv::Point2d q = OnRay(e, theta, rho);
      const cv::Point at(cvRound(q.x), cvRound(q.y));
      const bool in = inside.contains(at) && seen.at<uchar>(at);
      ray.radii.push_back(rho);
      ray.seen.push_back(in);
      ray.line.push_back(in && rims.at<uchar>(at));
      if (ray.line.back()) ray.lines.push_back(rho);
    }
  }
  // The ring's radius: where the most rays meet a line within kRingSpread of it (the first
  // line along a ray may be a lid's crease inside the rim).
  double radius = NAN;
  int most = 0;
  for (double candidate = 0.3; candidate <= 1.0; candidate += 0.02) {
    int meeting = 0;
    for (const Ray& ray : rays)
      meeting += std::any_of(ray.lines.begin(), ray.lines.end(), [candidate](double rho) {
        return std::abs(rho - candidate) <= kRingSpread;
      });
    if (meeting > most) most = meeting, radius = candidate;
  }
  if (most == 0) return {0.0, NAN};
  // Per ray: seen about the radius, and meeting a line there.
  std::vector<bool> counts(kRays, false), meets(kRays, false);
  for (int r = 0; r < kRays; ++r) {
    const Ray& ray = rays[r];
    int window = 0, looked = 0;
    for (size_t i = 0; i < ray.radii.size(); ++i) {
      if (std::abs(ray.radii[i] - radius) > kRingSpread) continue;
      ++window;
      looked += ray.seen[i];
      meets[r] = meets[r] || ray.line[i];
    }
    counts[r] = window > 0 && looked >= kRaySeen * window;
  }
  // A rim goes on round the eye: only runs of rays meeting it count; crow's feet run out
  // along a ray or two.
  const std::vector<bool> in_run = InLongRuns(meets);
  // Judged by sides: toward the nose, away from it, and below (above, the brows hide it). A
  // rim goes round all three; a crease under the eye meets one.
  std::array<int, 3> counted{}, near{};
  for (int r = 0; r < kRays; ++r) {
    if (!counts[r]) continue;
    const double theta = 2 * M_PI * r / kRays;
    const cv::Point2d way = OnRay(e, theta, 1.0) - e.centre;
    const double length = std::max(1e-9, cv::norm(way));
    const double toward[3] = {way.dot(e.inward), -way.dot(e.inward), way.dot(e.down)};
    const int side = int(std::max_element(toward, toward + 3) - toward);
    if (toward[side] < kSideCos * length) continue;  // between sides, or above
    ++counted[side];
    near[side] += in_run[r];
  }
  // On at least two sides: the middle of three judged, the lesser of two.
  std::vector<double> shares;
  for (int s = 0; s < 3; ++s)
    if (counted[s] >= kLeastSideRays) shares.push_back(double(near[s]) / counted[s]);
  if (shares.size() < 2) return {0.0, radius};
  std::sort(shares.begin(), shares.end());
  return {shares[shares.size() - 2], radius};
}

// The pixels of the pieces `labels` names (CV_32S) whose `keep` is set, as a mask.
cv::Mat PiecesKept(const cv::Mat& labels, const std::vector<uchar>& keep) {
  cv::Mat out(labels.size(), CV_8U);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* o = out.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) o[x] = keep[l[x]];
  }
  return out;
}

// `mask` without its 8-connected pieces smaller than `least` pixels.
cv::Mat WithoutSpecks(const cv::Mat& mask, double least) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<uchar> keep(n, 0);
  for (int i = 1; i < n; ++i) keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) >= least ? 255 : 0;
  return PiecesKept(labels, keep);
}

// The pieces of `weak` (8-connected) that hold a pixel of `strong`.
cv::Mat Followed(const cv::Mat& strong, const cv::Mat& weak) {
  cv::Mat labels;
  const int n = cv::connectedComponents(weak, labels, 8, CV_32S);
  std::vector<uchar> keep(n, 0);
  for (int y = 0; y < weak.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const uchar* s = strong.ptr<uchar>(y);
    for (int x = 0; x < weak.cols; ++x)
      if (s[x] && l[x] > 0) keep[l[x]] = 255;
  }
  return PiecesKept(labels, keep);
}

constexpr int kLeastFitted = 20;  // rim pixels to fit a lens's ellipse to
// A lens is at most this much taller than wide (across the eye against along it).
constexpr double kTallestLens = 1.05;
// How far from the fitted ellipse its lines are looked for to refit it (a share of the eyes'
// distance), and how wide the path along the refitted one is taken, in px (a thin rim's).
constexpr double kFitReach = 0.06;
constexpr int kPathPx = 3;

// An ellipse fitted to a lens's rim `points` about eye `e`, no taller than kTallestLens of
// its width: the sides and the bottom, which the rim found holds, leave its height loose, and
// a fit to them alone reaches up past the brows. Kept to the bottom, which they fix.
cv::RotatedRect LensFitted(const std::vector<cv::Point>& points, const EyeFrame& e) {
  cv::RotatedRect ring = cv::fitEllipse(points);
  const double a = ring.angle * M_PI / 180;
  const bool width_along = std::abs(std::cos(a) * e.along.x + std::sin(a) * e.along.y) > M_SQRT1_2;
  float& along = width_along ? ring.size.width : ring.size.height;
  float& across = width_along ? ring.size.height : ring.size.width;
  const float tallest = float(kTallestLens) * along;
  if (across > tallest) {
    ring.center += cv::Point2f(e.across * (0.5 * (across - tallest)));
    across = tallest;
  }
  return ring;
}

// A ring's rim completed where the search left it out (by the brows, whose hairs are thin
// and dark too, and where the top rim runs in front of or under them): an ellipse fitted to
// the rim found about the eye (within kRingSpread of its `radius`: the sides and the bottom
// hold it), and the thin lines (`weak`, box coordinates at `box`) along it that join that
// rim. Nothing when too little of a rim is found to fit one.
cv::Mat CompletedRing(const EyeFrame& e, double radius, const cv::Mat& rims, const cv::Mat& weak,
                      const cv::Rect& box, double unit) {
  cv::Mat out = cv::Mat::zeros(rims.size(), CV_8U);
  if (std::isnan(radius)) return out;
  std::vector<cv::Point> found, on;
  cv::findNonZero(rims, found);
  for (const cv::Point& q : found) {
    const cv::Point2d d = cv::Point2d(q) - e.centre;
    const double a = d.dot(e.along) / (kReachAlong * e.width),
                 c = d.dot(e.across) / (kReachAcross * e.width);
    if (std::abs(std::hypot(a, c) - radius) <= kRingSpread) on.push_back(q);
  }
  if (int(on.size()) < kLeastFitted) return out;
  // Fitted to the rim found, then again with the lines along it: the sides and bottom alone
  // leave the top a few px off.
  cv::RotatedRect ring = LensFitted(on, e);
  for (const bool last : {false, true}) {
    // A lens about the eye, as large as lenses are.
    const double big = std::max(ring.size.width, ring.size.height),
                 small = std::min(ring.size.width, ring.size.height);
    if (cv::norm(cv::Point2d(ring.center) - e.centre) > 0.6 * e.width || big > 3.5 * e.width ||
        small < 1.0 * e.width)
      return cv::Mat::zeros(rims.size(), CV_8U);
    cv::Mat path = cv::Mat::zeros(rims.size(), CV_8U);
    cv::ellipse(path, ring, 255, last ? kPathPx : 2 * int(std::lround(kFitReach * unit)) + 1);
    out.setTo(0);
    Followed(rims(box) & path(box), weak & path(box)).copyTo(out(box));
    // The refit takes only what is thin (past a brow the lines merge with its hairs); the last
    // path is as thin as a rim.
    if (last) break;
    std::vector<cv::Point> along;
    cv::findNonZero(OnlyThin(out, unit), along);
    if (int(along.size()) < kLeastFitted) break;
    ring = LensFitted(along, e);
  }
  return out;
}

}  // namespace

GlassesFound FindGlasses(const cv::Mat& frame, const Points& p, const FaceLayout& l,
                         const cv::Rect& roi, double unit, const cv::Mat& brows) {
  GlassesFound found;
  found.rims = cv::Mat::zeros(roi.size(), CV_32F);
  found.lenses = cv::Mat::zeros(roi.size(), CV_32F);
  found.around = cv::Mat::zeros(roi.size(), CV_32F);
  if (!l.has_features() || l.eyes.size() != 2) return found;
  std::array<EyeFrame, 2> eyes = {EyeFrameOf(p, l.eyes[0], roi), EyeFrameOf(p, l.eyes[1], roi)};
  const cv::Point2d down = -FaceUp(p, l);
  for (int i = 0; i < 2; ++i) {
    const cv::Point2d to = eyes[1 - i].centre - eyes[i].centre;
    eyes[i].inward = to * (1.0 / std::max(1e-9, cv::norm(to)));
    eyes[i].down = down;
  }
  // Where the frames are looked for: about each eye, past it, not on the brows.
  cv::Mat search = cv::Mat::zeros(roi.size(), CV_8U);
  for (const auto& e : eyes) FillEllipse(search, e, kReachAlong, kReachAcross, 255);
  for (const auto& e : eyes) FillEllipse(search, e, kInnerAlong, kInnerAcross, 0);
  const cv::Point2d at(roi.x, roi.y);
  for (const auto& brow : BrowsOf(l))
    cv::polylines(search, std::vector<std::vector<cv::Point>>{Polygon(p, brow, at)}, false, 0,
                  std::max(1, int(std::lround(kBrowWidth * unit))));
  if (!brows.empty()) search &= ~brows;
  const cv::Rect box = cv::boundingRect(search);
  if (box.area() < 16) return found;
  const cv::Mat lines = ThinLines(frame(box), unit);
  const cv::Mat where = search(box);
  const RimLevels level = RimLevelsOf(lines, where);
  const cv::Mat weak = lines > level.weak;
  cv::Mat rims = OnlyThin(Followed(lines > level.strong, weak & where), unit);
  const double width = 0.5 * (eyes[0].width + eyes[1].width);
  rims = WithoutSpecks(rims, kLeastPiece * width * width);
  // A ring about each eye: glasses have two.
  cv::Mat rims_full = cv::Mat::zeros(roi.size(), CV_8U);
  rims.copyTo(rims_full(box));
  found.ring = 1.0;
  cv::Mat lenses = cv::Mat::zeros(roi.size(), CV_8U);
  cv::Mat completed = cv::Mat::zeros(roi.size(), CV_8U);
  for (const auto& e : eyes) {
    const auto [share, radius] = RingAbout(e, rims_full, search);
    found.ring = std::min(found.ring, share);
    const double out = radius + 0.5 * kRingSpread;  // the ring's line may lie past its radius
    if (!std::isnan(radius)) FillEllipse(lenses, e, out * kReachAlong, out * kReachAcross, 255);
    if (share > 0) completed |= CompletedRing(e, radius, rims_full, weak, box, unit);
  }
  rims_full |= completed;
  // Around the frames, as far as the colour rule's cover of them spreads.
  const int halo = std::max(1, int(std::ceil(kHalo * unit)));
  cv::Mat around;
  cv::dilate(rims_full, around,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * halo + 1, 2 * halo + 1}));
  around.convertTo(found.around, CV_32F, 1.0 / 255);
  // Soft-edged, as the frame's own edge is (a pixel's blur).
  cv::dilate(rims_full, rims_full, cv::Mat());
  rims_full.convertTo(found.rims, CV_32F, 1.0 / 255);
  cv::GaussianBlur(found.rims, found.rims, {0, 0}, 0.7);
  lenses.convertTo(found.lenses, CV_32F, 1.0 / 255);
  found.lenses.setTo(0, rims_full);
  return found;
}

double GlassesPresence(double ring) { return Smoothstep(kNoGlasses, kGlasses, ring); }

}  // namespace retarget::composite
