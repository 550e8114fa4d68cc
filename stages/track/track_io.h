// Points supplied instead of the built-in tracker (docs/command-line.md), read frame by frame
// (a file is never held whole), and the JSON lines that `retarget track` writes.
//
// - JSON lines: {"frame": 0, "points": [[x, y], ...], "confidence": 0.9, "yaw": ..., ...};
//   0-based frames in increasing order; a missing frame has no face; [-1, -1] or null is an
//   unknown point. Optional, per point: "point_confidence": [0..1, ...] and "hidden": [the
//   indices of points behind the face's outline], and "irises": [[x, y, radius, confidence]
//   or null, one an eye (the image-left eye first)].
// - OpenFace 2.0 FeatureExtraction CSV: columns frame (1-based), success, confidence,
//   x_0..x_67, y_0..y_67 (OpenFace pads names with spaces).
// - A folder of per-frame .pts files (300-VW: 000001.pts is frame 0), 1-based coordinates
//   unless points_origin is 0.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "face/head_pose.h"
#include "face/iris.h"
#include "stages/rig/pts_io.h"

namespace retarget {

struct TrackedFace {
  TrackedFace() = default;
  TrackedFace(int64_t at, Points face_points, double face_confidence = 1.0,
              std::optional<HeadAngles> head = std::nullopt, PointTrust point_trust = {})
      : frame(at),
        points(std::move(face_points)),
        confidence(face_confidence),
        angles(head),
        trust(std::move(point_trust)) {}

  int64_t frame = 0;
  Points points;  // NaN = unknown
  double confidence = 1.0;
  std::optional<HeadAngles> angles;
  PointTrust trust;            // per point: "point_confidence" and "hidden" (empty: all trusted)
  std::array<Iris, 2> irises;  // "irises" (not found: none given)
};

class TrackReader {
 public:
  virtual ~TrackReader() = default;
  // The face of frame `frame` (called with increasing frames), nullopt when there is none.
  // RunError naming the file and line on malformed input.
  virtual std::optional<TrackedFace> ForFrame(int64_t frame) = 0;
  // The next face in frame order (after those handed out), nullopt at the end.
  virtual std::optional<TrackedFace> Next() = 0;
  // Points per face in the file (0 until the first face has been read).
  virtual int points() const = 0;
  // Where the points come from, for the log.
  virtual std::string source() const { return "the track file"; }
};

// Opens a JSON lines (.jsonl/.json) or OpenFace (.csv) file, or a folder of .pts files.
std::unique_ptr<TrackReader> OpenTrack(const std::string& path, int points_origin = 1);

// Faces already read or tracked (a first pass over the clip), handed out as a track file
// would be; `source` says where they came from.
std::unique_ptr<TrackReader> TrackInMemory(std::vector<TrackedFace> faces,
                                           std::string source = "the track file");

// One JSON line (no newline) for a tracked face.
std::string FormatTrackLine(const TrackedFace& face);
// Parses one JSON line; RunError "<where>: ..." when malformed.
TrackedFace ParseTrackLine(const std::string& line, const std::string& where);

}  // namespace retarget
