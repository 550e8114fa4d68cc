#include "stages/composite/compositor.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "stages/composite/blend.h"
#include "stages/composite/brows.h"
#include "stages/composite/covers.h"
#include "stages/composite/face_masks.h"
#include "stages/composite/follow.h"
#include "stages/composite/glasses.h"
#include "stages/composite/grain.h"
#include "stages/composite/skin_colour.h"
#include "stages/composite/tone.h"
#include "stages/composite/work_scale.h"

namespace retarget {

using namespace composite;  // the compositor's parts

namespace {

// The share of the face's own fade (its opacity from 1 down to 0) that is shown fully opaque.
constexpr double kOpaqueShare = 0.6;

// Whether the performer wears glasses follows the frames with a delay of about this many
// (glasses do not come and go; a frame that sees less of them must not drop them).
constexpr double kGlassesLag = 8;
// Where none have been seen, they are looked for on one frame in this many (found within a
// fifth of a second; looking costs a few milliseconds a frame at 720p).
constexpr int kGlassesLookEvery = 5;

// Where the face goes, as its opacity: inside its outline where it was textured, feathered,
// times its own opacity (the forehead band's fade, 1 to 0 up the band) held at 1 over the
// band's lower part, so that brows raised higher than the subject's stay covered. Empty when
// nothing would show. `mask`, `textured`: the hard masks; `holes`: the gaps inside the face
// they were filled over (empty when none).
cv::Mat FaceAlpha(const SynthesizedFace& face, const cv::Rect& roi, const cv::Rect& local,
                  double unit, const CompositeOptions& options, cv::Mat* mask, cv::Mat* textured,
                  cv::Mat* holes) {
  cv::compare(face.mask(local), 0, *textured, cv::CMP_GT);
  cv::bitwise_and(OutlineMask(face.points, face.outline, roi), *textured, *mask);
  if (cv::countNonZero(*mask) == 0) return {};
  // Gaps inside the face that no triangle textured (a sliver along a closing lid) are part
  // of it: feathered as edges, each made a hole the size of the feather, and the performer's
  // eye showed through the subject's.
  *holes = WithHolesFilled(*mask) & ~*mask;
  if (cv::countNonZero(*holes) == 0) {
    holes->release();  // none
  } else {
    *mask |= *holes;
    *textured |= *holes;
  }
  float peak = 0;
  cv::Mat alpha = FeatherAlpha(*mask, int(std::lround(options.feather_frac * unit)), &peak);
  if (peak <= 0) return {};  // too small to show
  cv::Mat opaque, own = face.mask(local);
  if (!holes->empty()) {  // the holes as opaque as the face around them
    cv::Mat around;
    cv::dilate(own, around, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
    own = own | (around & *holes);
  }
  own.convertTo(opaque, CV_32F, 1.0 / (255 * kOpaqueShare));
  cv::min(opaque, 1.0, opaque);
  return alpha.mul(opaque);
}

// The performer's face where known, else the drawn one; with a forehead band like it.
Points PerformerFace(const SynthesizedFace& face, const Points& performer, const FaceLayout& layout,
                     double unit) {
  if (performer.empty() || performer.size() > face.points.size()) return face.points;
  Points own(face.points.begin(), face.points.begin() + performer.size());
  for (size_t k = 0; k < performer.size(); ++k)
    if (IsKnown(performer[k])) own[k] = performer[k];
  if (layout.has_features() && face.points.size() == performer.size() + layout.brows.size())
    own = WithForehead(own, layout, unit);
  return own.size() == face.points.size() ? own : face.points;
}

// The skin areas of the face and the frame at the working scale (a whole number `factor` of
// pixels per working pixel, over the part of the face they fill: OpenCV's fast area
// averaging), with their colours. The skin areas run up the forehead band, whose shading the
// face takes so that its top blends; the performer's cover is looked for wherever the face
// goes (its band wider than theirs or not). Sure skin lies below the brows: the band may be
// hair (a fringe, a low hairline), which in the statistics would pass for skin and hide
// itself.
struct FaceAndFrame {
  WorkScale w;
  int factor = 1;
  cv::Size small;
  cv::Rect whole;                 // the part of the box the working pixels cover
  cv::Mat face_sure, frame_sure;  // at full scale, for the grain
  bool found = false;             // enough sure skin on both
  bool usable = false;            // and at the working scale
};

FaceAndFrame SkinAtWorkScale(const cv::Mat& synthesized, const cv::Mat& target,
                             const SynthesizedFace& face, const Points& theirs,
                             const cv::Mat& textured, const FaceLayout& layout, const cv::Rect& roi,
                             double unit, const CompositeOptions& options) {
  FaceAndFrame s;
  const std::vector<int>& sure =
      layout.has_features() && !layout.outline.empty() ? layout.outline : face.outline;
  const cv::Mat face_skin = SkinMask(face.points, face.outline, layout, roi, unit) & textured;
  const cv::Mat frame_skin = SkinMask(theirs, face.outline, layout, roi, unit);
  const cv::Mat frame_cover = SkinMask(theirs, face.outline, layout, roi, unit,
                                       OutlineMask(face.points, face.outline, roi));
  s.face_sure = SkinMask(face.points, sure, layout, roi, unit) & textured;
  s.frame_sure = SkinMask(theirs, sure, layout, roi, unit);
  s.found = cv::countNonZero(s.frame_sure) >= 20 && cv::countNonZero(s.face_sure) >= 20;
  if (!s.found) return s;
  WorkScale& w = s.w;
  s.factor = std::max(1, int(unit / kWorkEyes));
  w.scale = 1.0 / s.factor;
  s.small = cv::Size(std::max(1, roi.width / s.factor), std::max(1, roi.height / s.factor));
  s.whole = cv::Rect(0, 0, std::min(roi.width, s.small.width * s.factor),
                     std::min(roi.height, s.small.height * s.factor));
  w.face = SmallLab(synthesized(s.whole), s.small);
  w.frame = SmallLab(target(s.whole), s.small);
  w.face_skin = SmallMask(face_skin(s.whole), s.small);
  w.frame_skin = SmallMask(frame_skin(s.whole), s.small);
  w.frame_cover = SmallMask(frame_cover(s.whole), s.small);
  w.face_band = w.face_skin & ~SmallMask(OutlineMask(face.points, sure, roi)(s.whole), s.small);
  w.face_sure = SmallMask(s.face_sure(s.whole), s.small);
  w.frame_sure = SmallMask(s.frame_sure(s.whole), s.small);
  s.usable = cv::countNonZero(w.face_sure) >= 10 && cv::countNonZero(w.frame_sure) >= 10;
  w.face_colour.sigmas = w.frame_colour.sigmas = options.occlusion_sigmas;
  RobustStats(w.face, w.face_sure, &w.face_colour.centre, &w.face_colour.spread);
  RobustStats(w.frame, w.frame_sure, &w.frame_colour.centre, &w.frame_colour.spread);
  return s;
}

// The performer's brows, wherever they lie, are neither their skin nor cover: taken out of
// both. Around them, what is not lit skin is what is left of them (a soft edge, a part too
// faint to find), not shading: it would darken the shading the face takes. Returns the brows
// at full scale.
cv::Mat SetFrameBrowsApart(const cv::Mat& image, const Points& theirs, const FaceLayout& layout,
                           const cv::Rect& roi, double unit, FaceAndFrame* s) {
  WorkScale& w = s->w;
  cv::Mat frame_brows = FrameBrows(image, theirs, layout, roi, unit, s->factor, w.frame_colour);
  cv::Mat small_brows;
  cv::resize(frame_brows(s->whole), small_brows, s->small, 0, 0, cv::INTER_AREA);
  small_brows = small_brows > 0;
  w.frame_skin &= ~small_brows;
  w.frame_cover &= ~small_brows;
  const int r = std::max(1, int(std::lround(kBrowLeftReach * unit * w.scale)));
  cv::Mat around_brows;
  cv::dilate(small_brows, around_brows,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  KeepLitSkin(&w.frame_skin, w.frame_skin & around_brows, w.frame, w.frame_colour);
  return frame_brows;
}

// The performer's glasses are not their skin: a lens's reflection (green, white) would tint
// the face's tone and pass for cover. Taken out of the skin areas and their colour measured
// again.
void SetGlassesApart(const GlassesFound& glasses, FaceAndFrame* s) {
  WorkScale& w = s->w;
  cv::Mat on_glasses = cv::max(glasses.lenses, glasses.rims) > 0.5f;
  s->frame_sure &= ~on_glasses;
  cv::Mat any;
  cv::resize(on_glasses(s->whole), any, s->small, 0, 0, cv::INTER_AREA);
  const cv::Mat touched = any > 0;
  w.frame_skin &= ~touched;
  w.frame_sure &= ~touched;
  if (cv::countNonZero(w.frame_sure) >= 10)
    RobustStats(w.frame, w.frame_sure, &w.frame_colour.centre, &w.frame_colour.spread);
}

// What counts as cover follows the skins' colour models with this delay, in frames: it
// glides, follows a change of light within a few frames, and forgets where a run started
// (a segment's warm-up) far below a level's rounding.
constexpr double kCoverLag = 2;

// The two skins' colour models as what covers them is told by: followed over frames.
SkinColour FollowedColour(const SkinColour& now, cv::Vec3d* centre, cv::Vec3d* spread,
                          bool primed) {
  Follow(centre, now.centre, kCoverLag, primed);
  Follow(spread, now.spread, kCoverLag, primed);
  SkinColour followed = now;
  followed.centre = *centre, followed.spread = *spread;
  return followed;
}

// The glasses' rims kept in front of the face (composite.glasses: keep), by their presence;
// empty when none are.
cv::Mat KeptRims(const GlassesFound& glasses, double presence, const CompositeOptions& options) {
  if (presence <= 0 || options.glasses != GlassesMode::kKeep || glasses.rims.empty()) return {};
  return presence * glasses.rims;
}

// What stays in front of the face, 0..1 over the roi. The performer's: what covers their skin
// (colour), their glasses' frames kept whole (`kept_rims`; empty: left out) and nothing on the
// lenses. The
// subject's: what covers the photo's forehead (hair) is not pasted; below the brows, what is
// dark or not of skin colour is the subject's own (a beard, a moustache, glasses), and stays.
cv::Mat Covers(const FaceAndFrame& s, const GlassesFound& glasses, double presence,
               const cv::Mat& kept_rims, const cv::Rect& roi, double unit, CompositeState* state) {
  const double u = unit * s.w.scale;
  const bool primed = state->colours_primed;
  state->colours_primed = true;
  const cv::Mat performer = Occlusion(
      s.w.frame, s.w.frame_cover,
      FollowedColour(s.w.frame_colour, &state->performer_centre, &state->performer_spread, primed),
      u);
  const cv::Mat subject = Occlusion(
      s.w.face, s.w.face_band,
      FollowedColour(s.w.face_colour, &state->subject_centre, &state->subject_spread, primed), u);
  if (presence <= 0) return Upscaled(cv::max(performer, subject), s.factor, roi.size());
  // The glasses are drawn at full size (their frames are thin).
  cv::Mat theirs = Upscaled(performer, s.factor, roi.size());
  theirs = theirs.mul(1.0 - presence * cv::max(glasses.lenses, glasses.around));
  if (!kept_rims.empty()) theirs = cv::max(theirs, kept_rims);
  return cv::max(theirs, Upscaled(subject, s.factor, roi.size()));
}

}  // namespace

cv::Rect CompositeReads(const SynthesizedFace& face, const Points& performer,
                        const FaceLayout& layout, cv::Size image) {
  const cv::Rect bounds(0, 0, image.width, image.height);
  if (face.roi.empty() || face.points.empty()) return {};
  // The face's box (and a pixel or two about it, for Poisson blending's border).
  cv::Rect reads = (face.roi - cv::Point(2, 2) + cv::Size(4, 4)) & bounds;
  if (layout.has_features() && !performer.empty()) {
    const double unit = FaceUnit(face.points, layout);
    reads |= BrowsSearchArea(PerformerFace(face, performer, layout, unit), layout, unit, bounds);
  }
  return reads;
}

CompositeResult CompositeFace(cv::Mat& image, const SynthesizedFace& face, const Points& performer,
                              const FaceLayout& layout, const CompositeOptions& options,
                              double opacity, CompositeState* state) {
  CompositeResult result;
  if (face.roi.empty() || opacity <= 0 || face.points.empty()) return result;
  const cv::Rect roi = face.roi & cv::Rect(0, 0, image.cols, image.rows);
  if (roi.empty()) return result;
  const cv::Rect local(roi.x - face.roi.x, roi.y - face.roi.y, roi.width, roi.height);
  const double unit = FaceUnit(face.points, layout);
  cv::Mat mask, textured;
  cv::Mat holes;
  cv::Mat alpha = FaceAlpha(face, roi, local, unit, options, &mask, &textured, &holes);
  if (alpha.empty()) return result;

  cv::Mat frame_brows;   // the performer's brows as the frame shows them, when looked for
  GlassesFound glasses;  // and their glasses, acted on by their presence
  double glasses_presence = 0;
  cv::Mat kept_rims;  // their frames kept in front of the face (KeptRims)
  std::optional<SkinColour> frame_skin_colour;
  CompositeState scratch;
  if (!state) state = &scratch;
  const bool primed = state->primed;
  cv::Mat target = image(roi);
  cv::Mat synthesized = face.bgr(local);
  if (!holes.empty()) synthesized = WithHolesPainted(synthesized, holes);
  const Points theirs = PerformerFace(face, performer, layout, unit);
  if (options.color_correct || options.match_grain || options.occlusion) {
    FaceAndFrame s =
        SkinAtWorkScale(synthesized, target, face, theirs, textured, layout, roi, unit, options);
    if (s.found) {
      if (layout.has_features() && !performer.empty() && s.usable) {
        frame_skin_colour = s.w.frame_colour;
        frame_brows = SetFrameBrowsApart(image, theirs, layout, roi, unit, &s);
        if (options.occlusion &&
            (!primed || GlassesPresence(state->glasses) > 0 || --state->glasses_wait <= 0)) {
          glasses = FindGlasses(target, theirs, layout, roi, unit, frame_brows);
          Follow(&state->glasses, glasses.ring, kGlassesLag, primed);
          state->glasses_wait = kGlassesLookEvery;
          glasses_presence = GlassesPresence(state->glasses);
          if (glasses_presence > 0) SetGlassesApart(glasses, &s);
          kept_rims = KeptRims(glasses, glasses_presence, options);
        }
      }
      if (options.color_correct && s.usable)
        synthesized = ApplyTone(synthesized, Tone(s.w, unit, options, state, primed), s.factor);
      if (options.match_grain) {
        if (synthesized.datastart == face.bgr.datastart) synthesized = synthesized.clone();
        MatchGrain(synthesized, target, CheekMask(face.points, layout, roi, s.face_sure),
                   CheekMask(theirs, layout, roi, s.frame_sure), options, state, primed,
                   static_cast<uint64_t>(roi.x * 7919 + roi.y * 104729 + state->grain * 1e3));
      }
      if (options.occlusion && layout.has_features() && s.usable)
        alpha = alpha.mul(1.0 - Covers(s, glasses, glasses_presence, kept_rims, roi, unit, state));
      state->primed = true;
    }
  }
  if (options.mode == BlendMode::kPoisson && !PoissonClone(image, alpha, roi, &synthesized))
    return result;
  if (layout.has_features() && !performer.empty() && opacity >= 1)
    EraseUncoveredBrows(target, theirs, frame_brows, layout, roi, alpha, mask, unit,
                        frame_skin_colour ? &*frame_skin_colour : nullptr, kept_rims);
  if (opacity != 1) alpha *= opacity;
  BlendInto(target, synthesized, alpha);
  result.roi = roi;
  result.alpha = alpha;
  return result;
}

}  // namespace retarget
