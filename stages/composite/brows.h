// The performer's brows: found in the frame, set apart from their skin, and filled from the
// skin around where the drawn face does not cover them (one pair of brows shows, the
// subject's).
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

#include "face/face_layout.h"
#include "face/points.h"
#include "stages/composite/skin_colour.h"

namespace retarget::composite {

// How far around the brows found in the frame what is not lit skin is taken for what is
// left of them (a share of the eyes' distance).
constexpr double kBrowLeftReach = 0.15;

// Whether a pixel is lit skin's lightness: no darker than kFillDarkest spreads below the
// skin's centre (a brow's soft edge, a lid's shadow are).
bool LitSkin(const cv::Vec3f& p, const SkinColour& skin);

// Whether a pixel is as dark against the skin as a brow is.
bool BrowDark(const cv::Vec3f& p, const SkinColour& skin);

// `skin` less what of `where` is not lit skin, with its soft edge; all at the working scale.
void KeepLitSkin(cv::Mat* skin, const cv::Mat& where, const cv::Mat& lab, const SkinColour& colour);

// Where the performer's brows are looked for in the frame (FrameBrows): around their points,
// as far up as a brow and the skin above it reach.
cv::Rect BrowsSearchArea(const Points& p, const FaceLayout& l, double unit, const cv::Rect& bounds);

// The performer's own brows as the frame shows them: from each brow's points up the face,
// a run of pixels far darker than the skin that starts near the points and ends in lighter
// skin within a brow's height (a run that goes on is hair, and stays cover). The points of
// some brows (heavy or made up) lie along their lower edge or below it, so the brows are
// found in the image rather than drawn from the points alone. Looked at around the brows in
// `image` (past the face's box: what lies above them tells a brow from hair), `factor` times
// smaller; the mask returned is `roi`'s, full size. `skin`: the performer's.
cv::Mat FrameBrows(const cv::Mat& image, const Points& p, const FaceLayout& l, const cv::Rect& roi,
                   double unit, int factor, const SkinColour& skin);

// The performer's brows where the face does not cover them (brows raised above the subject's,
// or where the photo's forehead is hair and shows the frame): filled from the skin around, so
// one pair of brows shows, the subject's. The performer's brows: along their points, and
// `seen`, as the frame shows them (empty when not looked for). `kept`: roi-sized float 0..1,
// what is kept in front of the brows (glasses' rims that cross them), which stays (empty:
// nothing).
void EraseUncoveredBrows(cv::Mat& target, const Points& performer, const cv::Mat& seen,
                         const FaceLayout& l, const cv::Rect& roi, const cv::Mat& alpha,
                         const cv::Mat& inside, double unit, const SkinColour* skin,
                         const cv::Mat& kept = {});

}  // namespace retarget::composite
