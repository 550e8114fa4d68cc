// A closing eye covered by lid skin, its lashes a thin dark line along the lid.
//
// The mesh closes an eye by stretching the band between the brow and the upper lid down over
// it. That band holds the lashes and the lid's dark edge along its lower side, and the stretch
// widens them into a dark wedge over the shut eye, streaked where the band's texture is drawn
// out (a real photo's lashes are 10-20% of the eye's width high; the band above them as little
// again). So where a drawn eye is more closed than at rest it is drawn again, as much as it is
// closed, in two strips: the lashes at their own height along the drawn lid, and above them
// skin, fading out toward the brow.
//
// Both are painted, not mapped from a photo: no photo shows a shut lid's skin, and every patch
// of an open eye's surround holds lashes, a crease or a corner that a stretch turns to streaks.
// The skin is the face's as drawn under the lower lid: a shut lid catches the light as that
// skin does, where an open eye's surround under the brow is often in shadow or eye shadow.
// The strips fade out toward the brow and past the corners into the face as drawn, and the
// compositor's grain match gives the skin its grain.
// The lashes' dark is measured once in each photo, and blended by the face's weights.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <vector>

#include "face/face_layout.h"
#include "face/face_results.h"
#include "stages/synthesize/texture_mapper.h"

namespace retarget {

// How high a photo's lash band reaches above an eye's upper lid, over the eye's width: from
// the lid (`contour`: the eye's 6 points, face/iris.h's order) up along the perpendicular to
// the corners' line, to where the grey rises most of the way from the band's darkest to the
// skin above it. kDefaultLashShare where nothing stands out.
inline constexpr double kDefaultLashShare = 0.1;
double LashShare(const cv::Mat& gray, const Points& contour, const Points& brow);

class LidPainter {
 public:
  // `photos`' images are shared, not copied; `layout` has the features (ibug68).
  LidPainter(const std::vector<TexturePhoto>& photos, const FaceLayout& layout);

  // Over `face` (drawn on a frame of `canvas` size), the upper lids of the eyes that `drawn`
  // shows more closed than `rest` (both the rig's points in frame px), as much as they are
  // closed; `sources` as the face was blended.
  void Paint(SynthesizedFace* face, const Points& drawn, const Points& rest,
             const std::vector<BlendSource>& sources, cv::Size canvas) const;

 private:
  FaceLayout layout_;
  std::vector<std::array<double, 2>> lash_share_;      // per photo, per eye
  std::vector<std::array<cv::Vec3f, 2>> lash_colour_;  // per photo, per eye: the lashes' dark
  Points texture_points_;            // the strips' points in the texture painted each frame
  std::vector<Triangle> triangles_;  // the strips' mesh
};

}  // namespace retarget
