// A closing eye covered by its own lid's skin, its lashes kept thin.
//
// The mesh closes an eye by stretching the band between the brow and the upper lid down over
// it. That band holds the lashes and the lid's dark edge along its lower side, and the stretch
// widens them into a dark wedge over the shut eye (a real photo's lashes are 10-20% of the
// eye's width high; the band above them as little again). So each photo's lash band is
// measured once (how far above the upper lid its dark edge gives way to skin), and where a
// drawn eye is more closed than at rest, the band is drawn again in two strips: the lashes at
// their own height along the drawn lid, and above them skin, fading out toward the brow. The
// skin comes from under the lower lid: an open eye's lid skin lies folded under the brow,
// often too thin to stretch (a low brow meets the lashes). Texture and blend as the face's (a
// TextureMapper over the photos the face is drawn from, by their weights), by how closed the eye
// is.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <memory>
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
  // The strips' points as drawn: per eye, rows of 4 (corner, lid, lid, corner): the upper
  // lid, the lashes' top above it (twice: the lashes' strip ends there, the skin's starts),
  // the skin drawn whole, and the skin's top toward the brow. And the same rows in a photo:
  // the lid and its lashes, then the skin under the lower lid.
  Points StripPoints(const Points& face, const std::array<double, 2>& lash_share) const;
  Points SourcePoints(const Points& photo, const std::array<double, 2>& lash_share) const;

  FaceLayout layout_;
  std::vector<std::array<double, 2>> lash_share_;  // per photo, per eye
  std::unique_ptr<TextureMapper> mapper_;
};

}  // namespace retarget
