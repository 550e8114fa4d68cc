#include "face/face_layout.h"

#include <algorithm>

namespace retarget {

int FaceLayout::region(const std::string& name) const {
  const auto it = std::find(regions.begin(), regions.end(), name);
  return it == regions.end() ? -1 : static_cast<int>(it - regions.begin());
}

int FaceLayout::main_region(int k) const {
  const auto& m = membership[k];
  return static_cast<int>(std::max_element(m.begin(), m.end()) - m.begin());
}

std::vector<std::pair<int, int>> LipPairs(const FaceLayout& l) {
  // The inner lips' polygon: corner, upper lip, corner, lower lip back.
  std::vector<std::pair<int, int>> pairs;
  const int n = static_cast<int>(l.inner_lips.size());
  for (int i = 1; i < n / 2; ++i) pairs.push_back({l.inner_lips[i], l.inner_lips[n - i]});
  return pairs;
}

std::vector<std::pair<int, int>> LidPairs(const FaceLayout& l) {
  std::vector<std::pair<int, int>> pairs;
  if (!l.has_features()) return pairs;
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < 2; ++i) pairs.push_back({l.upper_lids[e][i], l.lower_lids[e][i]});
  return pairs;
}

FaceLayout GenericLayout(int n_points) {
  FaceLayout layout;
  layout.regions = {"face"};
  layout.membership.assign(n_points, {1.0});
  return layout;
}

double EyeDistance(const Points& points, const FaceLayout& layout) {
  return cv::norm(Centroid(points, layout.eyes[0]) - Centroid(points, layout.eyes[1]));
}

double EyeOpening(const Points& points, const FaceLayout& layout, int eye) {
  double sum = 0;
  for (int i = 0; i < 2; ++i)
    sum += cv::norm(points[layout.lower_lids[eye][i]] - points[layout.upper_lids[eye][i]]);
  return sum / 2;
}

Points MirrorIbug68(const Points& points, int width) {
  static const int partner[68] = {
      16, 15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4,  3,  2,  1,  0,  26, 25, 24, 23, 22, 21,
      20, 19, 18, 17, 27, 28, 29, 30, 35, 34, 33, 32, 31, 45, 44, 43, 42, 47, 46, 39, 38, 37, 36,
      41, 40, 54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55, 64, 63, 62, 61, 60, 67, 66, 65};
  Points out(68);
  for (int k = 0; k < 68; ++k)
    out[k] = {double(width - 1) - points[partner[k]].x, points[partner[k]].y};
  return out;
}

FaceLayout Ibug68Layout() {
  FaceLayout l;
  l.regions = {"mouth", "eyes", "brows"};
  l.membership.assign(68, {0, 0, 0});
  auto set = [&](int k, double mouth, double eyes, double brows) {
    l.membership[k] = {mouth, eyes, brows};
  };
  // The jaw moves with the mouth (it opens with it), least near the ears, which sit at eye
  // height.
  const double jaw_mouth[17] = {0.3, 0.3, 0.6, 0.8, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0.8, 0.6, 0.3, 0.3};
  for (int k = 0; k <= 16; ++k) set(k, jaw_mouth[k], 1 - jaw_mouth[k], 0);
  for (int k = 17; k <= 26; ++k) set(k, 0, 0, 1);
  // The nose between them: its bridge with the eyes and brows, its base with the mouth.
  set(27, 0, 0.5, 0.5);
  set(28, 0, 1, 0);
  set(29, 0.3, 0.7, 0);
  set(30, 0.5, 0.5, 0);
  for (int k = 31; k <= 35; ++k) set(k, 0.7, 0.3, 0);
  for (int k = 36; k <= 47; ++k) set(k, 0, 1, 0);
  for (int k = 48; k <= 67; ++k) set(k, 1, 0, 0);

  for (int k = 0; k <= 16; ++k) l.jaw.push_back(k);
  for (int k = 17; k <= 26; ++k) l.brows.push_back(k);
  l.outline = l.jaw;
  for (int k = 26; k >= 17; --k) l.outline.push_back(k);
  for (int k = 60; k <= 67; ++k) l.inner_lips.push_back(k);
  for (int k = 48; k <= 59; ++k) l.outer_lips.push_back(k);
  l.eyes[0] = {36, 37, 38, 39, 40, 41};
  l.eyes[1] = {42, 43, 44, 45, 46, 47};
  l.eye_corners = {{{36, 39}, {45, 42}}};
  l.upper_lids = {{{37, 38}, {44, 43}}};
  l.lower_lids = {{{41, 40}, {46, 47}}};
  l.mouth_corners = {48, 54};
  l.lip_centres = {62, 66};
  l.outer_lip_centres = {51, 57};
  l.mouth_mesh = {// The upper lip: outer 48..54 over inner 60..64.
                  {48, 49, 60},
                  {60, 49, 61},
                  {49, 50, 61},
                  {50, 51, 61},
                  {61, 51, 62},
                  {51, 52, 63},
                  {51, 63, 62},
                  {52, 53, 63},
                  {53, 64, 63},
                  {53, 54, 64},
                  // The lower lip: outer 54..59, 48 under inner 64..67, 60.
                  {54, 55, 64},
                  {64, 55, 65},
                  {55, 56, 65},
                  {56, 57, 65},
                  {65, 57, 66},
                  {57, 58, 67},
                  {57, 67, 66},
                  {58, 59, 67},
                  {59, 60, 67},
                  {59, 48, 60},
                  // The inside, between the inner lips.
                  {60, 61, 67},
                  {61, 62, 66},
                  {61, 66, 67},
                  {62, 63, 66},
                  {63, 65, 66},
                  {63, 64, 65}};
  l.cheeks[0] = {1, 2, 3, 4, 48, 31, 40, 41};
  l.cheeks[1] = {15, 14, 13, 12, 54, 35, 47, 46};
  l.nose_base = 33;
  l.chin = 8;
  return l;
}

}  // namespace retarget
