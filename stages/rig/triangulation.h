// The triangle mesh of a rig: Delaunay triangulation of a mean shape, cleaned, or triangles
// from a file; and the checks every mesh must pass.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <utility>
#include <vector>

#include "face/face_layout.h"
#include "stages/rig/pts_io.h"

namespace retarget {

using Triangle = cv::Vec3i;  // point indices, counter-clockwise on screen (y down: area < 0)

// Signed area of triangle t in `points` (positive: clockwise on screen, i.e. counter-
// clockwise in x-right/y-up terms).
double SignedArea(const Points& points, const Triangle& t);

// The share s of `motion` (0..`reach`) at which a triangle of `mesh` first shrinks to `least`
// of its signed area on `rest` (0: turns over) as every point moves by s times its motion;
// `reach` when none does by then. Each triangle's area along the way is a quadratic in s, so
// the share is exact and changes continuously with the motion. Triangles under an area of 1
// on `rest` are left out (they have no side to face).
double FoldingShare(const Points& rest, const Points& motion, const std::vector<Triangle>& mesh,
                    double least, double reach);

// Whether every corner of `t` is one of `polygon`'s points.
bool AllIn(const Triangle& t, const std::vector<int>& polygon);
// Whether `t` lies inside an opening that closes: an eye between its lids or the mouth between
// its inner lips (false without the features).
bool InOpening(const Triangle& t, const FaceLayout& layout);

// How much of its bounding box a face's mesh covers, signed: the sum of SignedArea over the
// triangles whose points are all known, divided by the box of those points (0 when the box
// or the known triangles are empty). A face keeps the sign of its rig photos and covers
// about half its box; a mirrored face has the opposite sign, points collapsed onto a line or
// a point have about 0.
// `known`, when given, is set to the number of triangles counted.
double MeshCoverage(const Points& points, const std::vector<Triangle>& mesh, int* known = nullptr);

// The mean of several views after aligning each to the first by a similarity transform.
Points MeanShape(const std::vector<Points>& views);

// Delaunay on `shape`, without slivers on the border (smallest angle below
// `min_border_angle_deg`) and, when `outline` is not empty, without triangles whose centroid
// lies outside that polygon (point indices in order). Every triangle is oriented like the
// first one's majority so that all have the same sign of SignedArea in `shape`.
std::vector<Triangle> AutoTriangles(const Points& shape, const std::vector<int>& outline,
                                    double min_border_angle_deg = 12.0);

// `shape` with its mouth open: the inner lips' `lip_pairs` (upper, lower) moved apart to a
// third of the lips' height (`upper_outer` to `lower_outer`). A mean of closed mouths has its
// inner lips on top of each other, which Delaunay cannot tell apart: triangulated open, the
// mesh has both lips and an inside that opens.
Points WithMouthOpen(const Points& shape, const std::vector<std::pair<int, int>>& lip_pairs,
                     int upper_outer, int lower_outer);

// `mesh` with the mouth's triangles (those of the lips' points only) replaced by the layout's
// mouth mesh, oriented like the rest on `shape`.
std::vector<Triangle> WithMouthMesh(const std::vector<Triangle>& mesh, const FaceLayout& layout,
                                    const Points& shape);

// "i j k" lines, 0-based; RunError "<name>: line L: ..." when malformed or out of range.
// `lines`, when given, gets each triangle's line number.
std::vector<Triangle> ParseTriangles(const std::string& text, const std::string& name, int n_points,
                                     std::vector<int>* lines = nullptr);

// A mesh written in either winding, or in both, turned to the project's (counter-clockwise
// on screen, SignedArea < 0) triangle by triangle on the photos' `mean` shape.
struct MeshOrientation {
  std::vector<int> degenerate;  // no area on the mean shape: nothing to orient (an error)
  // Oriented on the mean, but going round the other way in most photos: folded (those
  // photos give it no texture; a turned photo folds a few near its silhouette, which is
  // fine), with the photos it is folded in.
  std::vector<std::pair<int, std::vector<int>>> folded;
};
MeshOrientation OrientTriangles(const Points& mean, const std::vector<Points>& photos,
                                std::vector<Triangle>* mesh, double min_area = 1e-3);

// The problems of a mesh on `shape`: degenerate (area below min_area) and inverted triangles
// (sign opposite to the majority), one message each ("triangle 12 (3 4 5): degenerate").
std::vector<std::string> CheckTriangles(const Points& shape, const std::vector<Triangle>& mesh,
                                        double min_area = 1e-3);

// The ibug68 face outline: jaw 0..16, then the brows' top from 26 back to 17.
std::vector<int> Ibug68Outline();

}  // namespace retarget
