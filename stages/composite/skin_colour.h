// Colour as the compositor judges it: CIELAB both ways (fast, by tables), a skin's robust
// colour model, and how far a pixel lies from it.
// (Parts of the compositor, compositor.h; internal to it.)
#pragma once

#include <opencv2/core.hpp>

namespace retarget::composite {

// A robust centre and spread of each channel over `mask`: median and 1.48 MAD (what covers
// the skin must not widen the skin's own model). `lab`: float, 3 channels.
void RobustStats(const cv::Mat& lab, const cv::Mat& mask, cv::Vec3d* centre, cv::Vec3d* spread);

// A skin's colour: its robust centre and spread (Lab, as BgrToLab gives), and the distance
// in spreads past which a pixel is not that skin.
struct SkinColour {
  cv::Vec3d centre, spread;
  double sigmas = 4;
};

// How far a pixel is from the skin's colour, in spreads: its chroma's distance, or how much
// darker it is over kDarkShare (lighter is light, not cover). Cover past the skin's `sigmas`.
double SkinDistance(const cv::Vec3f& p, const SkinColour& skin);

// 8-bit BGR to CIELAB (D65, sRGB), float in OpenCV's 8-bit Lab units (L 0..255, a and b
// around 128), as cv::cvtColor's 8-bit conversion but several times faster: tables for the
// sRGB curve and the cube root.
cv::Mat BgrToLab(const cv::Mat& bgr);

// CIELAB (float, OpenCV's 8-bit units as BgrToLab gives) back to BGR, float 0..255: the
// inverse of BgrToLab, with a table for the sRGB curve.
cv::Mat LabToBgr(const cv::Mat& lab);

}  // namespace retarget::composite
