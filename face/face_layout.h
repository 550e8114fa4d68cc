// What the points of a scheme are: the expression regions and the face's features.
//
// Expression regions (mouth, eyes, brows) each mix the rig's expressions with weights of
// their own. Every point belongs to them by a membership that sums to one; points between
// regions (nose, cheeks, the jaw near the ears) share, so that shape and texture change
// smoothly across region borders. A scheme without known features (custom) has one region,
// "face", and no features.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "face/points.h"

namespace retarget {

struct FaceLayout {
  std::vector<std::string> regions;             // names, e.g. "mouth", "eyes", "brows"
  std::vector<std::vector<double>> membership;  // [point][region], each row sums to 1

  // Features (ibug68); empty for schemes without them.
  std::vector<int> outline;              // the face outline polygon: jaw, then brows' top back
  std::vector<int> jaw;                  // ear to ear round the chin
  std::vector<int> brows;                // image-left brow outer to inner, then the other
  std::vector<int> inner_lips;           // the mouth opening's polygon
  std::vector<int> outer_lips;           // the lips' outline polygon
  std::array<std::vector<int>, 2> eyes;  // each eye's polygon: corner, upper lid, corner, lower
  std::array<std::array<int, 2>, 2> eye_corners{};  // per eye: outer, inner
  std::array<std::array<int, 2>, 2> upper_lids{};   // per eye, above the lower pair
  std::array<std::array<int, 2>, 2> lower_lids{};
  std::array<int, 2> mouth_corners{};
  std::array<int, 2> lip_centres{};        // inner lips: upper, lower (the mouth's opening)
  std::array<int, 2> outer_lip_centres{};  // outer lips: upper, lower
  int nose_base = -1, chin = -1;
  // The lips and the mouth's inside as triangles (Delaunay cannot be trusted to keep the two
  // lips apart across the opening): the outer lip polygon, filled.
  std::vector<std::array<int, 3>> mouth_mesh;
  // The cheeks' polygons: the smooth skin between the eyes, the nose, the mouth and the jaw.
  std::array<std::vector<int>, 2> cheeks;

  bool has_features() const { return !inner_lips.empty(); }
  int region(const std::string& name) const;  // index, or -1
  // The region with the largest membership of point k.
  int main_region(int k) const;
};

// The inner lips' points that meet when the mouth closes, upper with lower; and each eye's
// upper lid points with the lower ones below them.
std::vector<std::pair<int, int>> LipPairs(const FaceLayout& layout);
std::vector<std::pair<int, int>> LidPairs(const FaceLayout& layout);

// The centre of the points `idx` of `points` (2-D or 3-D).
template <class P>
P Centroid(const std::vector<P>& points, const std::vector<int>& idx) {
  P sum{};
  for (int i : idx) sum += points[i];
  return sum * (1.0 / double(idx.size()));
}

// The distance between the eyes' centres, the face's unit (a layout with features).
double EyeDistance(const Points& points, const FaceLayout& layout);
// How far eye `eye`'s lids are apart: the mean distance of its lid pairs, in px.
double EyeOpening(const Points& points, const FaceLayout& layout, int eye);

FaceLayout Ibug68Layout();
// The 68 points of the horizontally mirrored image (`width` px wide): left and right swap,
// so each point takes its mirror partner's place.
Points MirrorIbug68(const Points& points, int width);
// One region, "face", for any scheme of n points.
FaceLayout GenericLayout(int n_points);

}  // namespace retarget
