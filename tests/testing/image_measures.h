// Comparison measures for tests and benches: PSNR and SSIM over a mask, points against their
// truth, and a thin-plate-spline warp (the peer that the paper's method is measured against).
#pragma once

#include <opencv2/core.hpp>

#include "stages/rig/pts_io.h"

namespace retarget::testing {

// Mean point distance over the diagonal of the true points' bounding box: the usual
// normalisation of 300-W style benchmarks when the box, not the eyes, is known.
double NormalisedPointError(const Points& got, const Points& truth);

// A track's jitter: the RMS frame-to-frame change of its points' error (found minus true, in
// pixels times each frame's `scale`: 1 / the face's diagonal, say), over the points from
// `first` on (17: the inner ones, brows to mouth, without the jaw's outline). A frame without
// a face breaks the sequence.
class PointJitter {
 public:
  explicit PointJitter(size_t first = 0) : first_(first) {}
  void Add(const Points& got, const Points& truth, double scale = 1);
  void Break() { previous_.clear(); }
  double Rms() const;

 private:
  size_t first_;
  Points previous_;  // the last frame's errors
  double sum_ = 0;
  int n_ = 0;
};

// Where a face is measured: inside the convex hull of its points, `inset_px` in (an odd
// size of the erosion's disc), on a mask of `size`.
cv::Mat FaceRegion(const Points& points, cv::Size size, int inset_px = 9);

// Peak signal-to-noise ratio in dB of a against b (8-bit, same size and type) over the
// non-zero pixels of `mask` (empty: everywhere).
double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = {});

// Structural similarity (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5) of the grey
// images of a and b, averaged over `mask` (empty: everywhere).
double Ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = {});

// The 2-D thin-plate spline through `from` -> `to` (known points only, 3 or more), with its
// affine part: exact at the points, smooth (least bending) between them.
class ThinPlateSpline {
 public:
  ThinPlateSpline(const Points& from, const Points& to);
  cv::Point2d operator()(const cv::Point2d& p) const;

 private:
  Points centres_;
  cv::Mat coefficients_;  // (n + 3) x 2: the kernels' weights, then the affine part
};

// The points the paper marks to drive a rig (Fig. 5; iBUG numbering): eye corners, nose base,
// mouth corners, jaw ends. `all` with only those kept, the others NaN.
Points PaperMarked(const Points& all);

// `image` warped so that its points `from` land on `to` (a thin-plate spline through the
// known points of both), on a canvas of `size`.
cv::Mat WarpThinPlate(const cv::Mat& image, const Points& from, const Points& to, cv::Size size);

}  // namespace retarget::testing
