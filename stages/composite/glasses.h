// The performer's glasses: their frames found as thin lines around the eyes that close into
// a ring about each, kept whole in front of the face (or left out); inside the rings, on the
// lenses, what departs from skin (a reflection, the performer's own eyes behind the glass) is
// not cover: the subject's eyes show through clean lenses. The colour rule alone kept the
// reflections and lost the thin rims (glasses half removed).
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

#include "face/face_layout.h"
#include "face/points.h"

namespace retarget::composite {

struct GlassesFound {
  cv::Mat rims;     // roi-sized float 0..1: the frames (rims, bridge), soft-edged
  cv::Mat lenses;   // roi-sized float 0..1: inside the rims
  cv::Mat around;   // roi-sized float 0..1: the rims and what of them blurs into the skin
  double ring = 0;  // how much of a ring was found about the eyes (the lesser eye's), 0..1
};

// Looks for glasses in `frame` (8-bit BGR, the roi of the image) around the eyes of the
// performer's points `p` (image coordinates). `brows`: roi-sized, the performer's brows as
// the frame shows them (empty: their points alone), which are thin and dark too and are left
// out of the search.
GlassesFound FindGlasses(const cv::Mat& frame, const Points& p, const FaceLayout& l,
                         const cv::Rect& roi, double unit, const cv::Mat& brows);

// How much of the glasses found to act on, from the ring share followed over frames: none
// up to 0.05 (wrinkles, lashes and a lid's crease make pieces of a ring on one side at
// most), all from 0.2 on, smoothly between.
double GlassesPresence(double ring);

}  // namespace retarget::composite
