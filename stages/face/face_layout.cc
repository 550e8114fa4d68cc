#include "stages/face/face_layout.h"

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

FaceLayout GenericLayout(int n_points) {
  FaceLayout layout;
  layout.regions = {"face"};
  layout.membership.assign(n_points, {1.0});
  return layout;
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
  l.nose_base = 33;
  l.chin = 8;
  return l;
}

}  // namespace retarget
