// The synthesized face laid over the performer's frame so that it belongs to the head it is
// put on (paper Fig. 5 and 7: hair, outline and background stay the frame's).
//
// - Where: inside the drawn face's outline (its jaw already on the performer's jaw line, its
//   top in the forehead band); alpha rises with the distance inside the edge over a feather
//   that scales with the face, times the face's own opacity (which fades out up the
//   forehead). Nothing outside the outline changes.
// - Tone: in CIELAB, on skin only (eyes, brows, lips and nostrils left out): lightness and
//   chroma by the performer's, a low-pass of their skin taking the place of the subject's
//   (the subject's detail kept, its chroma detail scaled by the skins' spreads). The spreads
//   are smoothed over time, so the tone does not flicker.
// - Look: the texture's high-frequency energy matched to the performer's skin, by blurring a
//   photo sharper than the video, or sharpening one softer (and grain where detail alone
//   falls short).
// - Occlusion: where the frame departs far from the performer's own skin in colour (glasses'
//   frames, a dark strand of hair, a microphone) inside the skin areas, the frame's pixels win.
//   Things of skin colour (a hand) are not caught. The performer's glasses: their thin frames
//   found as rings about the eyes and kept whole; on the lenses nothing is cover.
// Poisson blending (cv::seamlessClone of the toned face) is the alternative mode.
//
// compositor.cc is the order of these steps; each part decides in a file of its own:
// face_masks (outline, skin areas, cheeks), skin_colour (Lab, a skin's colour model),
// work_scale (the low-frequency working copy), tone, grain (the look), brows (the
// performer's, set apart and filled), covers (what stays in front), blend (alpha, the blend,
// Poisson).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "face/face_layout.h"
#include "face/face_results.h"

namespace retarget {

enum class BlendMode { kFeather, kPoisson };
// The performer's glasses: their frames kept whole over the face, or left out of it.
enum class GlassesMode { kKeep, kRemove };

struct CompositeOptions {
  BlendMode mode = BlendMode::kFeather;
  double feather_frac = 0.2;      // soft edge inside the outline, a share of the eyes' distance
  bool color_correct = true;      // the performer's skin tone and shading
  double color_sigma_frac = 0.2;  // tone and shading low-pass, a share of the eyes' distance
  bool match_grain = true;        // the performer's sharpness and grain
  bool occlusion = true;          // the frame wins where something covers the performer's skin
  double occlusion_sigmas = 4.0;  // how far from the performer's skin colour counts as cover
  GlassesMode glasses = GlassesMode::kKeep;  // the performer's glasses (with occlusion)
  double temporal_smoothing = 4;             // tone statistics: delay of about this many frames
  int fade_frames = 6;  // video: frames over which a face fades back in after a loss
};

struct CompositeResult {
  static constexpr const char* kSlot = "composite";
  cv::Rect roi;   // the region that may have changed
  cv::Mat alpha;  // roi-sized, float 0..1 (after `opacity`)
};

// What compositing carries from frame to frame: the smoothed tone and look.
struct CompositeState {
  bool primed = false;
  cv::Vec3d subject_std, performer_std;  // robust spreads of L, a, b on skin
  // The skins' colour models that tell what covers them, followed over frames: what counts
  // as cover changes smoothly, not with each frame's estimate.
  cv::Vec3d subject_centre, subject_spread, performer_centre, performer_spread;
  bool colours_primed = false;  // the models hold a frame's (a frame may prime the rest only)
  double blur_sigma = 0, sharpen = 0, grain = 0;
  double glasses = 0;    // the share of a ring of glasses found about the performer's eyes
  int glasses_wait = 0;  // frames until they are looked for again (none seen)
};

// Composites `face` into `image` (8-bit BGR, modified in place). `performer`: the frame's
// tracked points (the rig's N, NaN unknown; empty: the face's own). `layout` names the
// features. `opacity` scales alpha (fades in and out of lost stretches). `state`, when
// given, smooths the tone over frames.
CompositeResult CompositeFace(cv::Mat& image, const SynthesizedFace& face, const Points& performer,
                              const FaceLayout& layout, const CompositeOptions& options,
                              double opacity = 1.0, CompositeState* state = nullptr);

// The part of an image of `image` size that CompositeFace reads for these arguments: the
// face's box, and where the performer's brows are looked for.
cv::Rect CompositeReads(const SynthesizedFace& face, const Points& performer,
                        const FaceLayout& layout, cv::Size image);

}  // namespace retarget
