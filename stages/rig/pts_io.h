// The 300-W / iBUG `.pts` landmark format:
//
//   version: 1
//   n_points: 68
//   {
//   x y
//   ...
//   }
//
// A point written "-1 -1" is unknown (AFLW's convention) and is read as NaN. `origin` is
// the coordinate of the first pixel's centre in the file: 1 for 300-W files, 0 for OpenCV
// and dlib; coordinates are returned with pixel centres at integers (origin 0).
#pragma once

#include <string>

#include "face/points.h"

namespace retarget {

// Parses `.pts` text; RunError "<origin_name>: line L: ..." when malformed.
Points ParsePts(const std::string& text, const std::string& origin_name, int origin);
// Reads a file; RunError naming it when missing or malformed.
Points ReadPts(const std::string& path, int origin);
// The `.pts` text for `points` (unknown points as -1 -1), in `origin` coordinates.
std::string FormatPts(const Points& points, int origin);
// Writes through a SafeOutput (replacing an existing file); RunError on failure.
void WritePts(const std::string& path, const Points& points, int origin);

}  // namespace retarget
