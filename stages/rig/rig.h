// The subject rig folder (docs/rig.md): rig.yaml, the photos and their points.
//
// LoadRig reads and validates everything before any frame is touched: every problem is a
// ConfigError naming the file, the key and the index ("subject/rig.yaml: images[2].file:
// smile_left.jpg: no such file"). Photos without a points file get their points from the
// landmark detector passed in (scheme ibug68 only).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "face/face_layout.h"
#include "stages/rig/pts_io.h"
#include "stages/rig/triangulation.h"

namespace retarget {

enum class PointScheme { kIbug68, kCustom };

struct RigPhoto {
  std::string file;              // as rig.yaml names it, relative to the folder
  std::string points_file;       // relative to the folder
  int expression = 0;            // index into Rig::expressions
  cv::Mat image;                 // 8-bit BGR (empty when images were not loaded)
  cv::Size size;                 // of the image
  Points points;                 // N points, pixel centres at integers, NaN = unknown
  bool points_detected = false;  // from the detector, not a file
  // ibug68: the irises' centres where the .pts gives them (its points 69 and 70, the
  // image-left eye first); NaN: found in the image.
  std::array<cv::Point2d, 2> irises{cv::Point2d(NAN, NAN), cv::Point2d(NAN, NAN)};
};

struct ControlPoints {
  std::vector<int> indices;
  std::vector<cv::Point3d> xyz;  // head frame (docs/conventions.md)
};

struct Rig {
  std::string folder;
  PointScheme scheme = PointScheme::kIbug68;
  int points_origin = 0;
  int n_points = 0;
  std::vector<std::string> expressions;
  std::vector<RigPhoto> photos;
  std::vector<Triangle> triangles;
  bool auto_triangles = true;
  std::vector<int> rigid_points;
  std::optional<ControlPoints> control_points;
  std::vector<std::string> warnings;  // accepted, but worth saying ("'smile' has one pose")
  // What the rig can and cannot do that is its design, not a fault: `rig check` shows them,
  // the job logs them as information ("one photo: ...").
  std::vector<std::string> notes;

  std::string yaml_path() const { return folder + "/rig.yaml"; }
  std::vector<int> PhotosOf(int expression) const;
};

// Detects the points of a photo (ibug68 order); throws RunError when it finds no face.
// What a loaded rig keeps of its photos: their pixels, or only their sizes (rig landmarks,
// quick checks).
enum class PhotoPixels { kKept, kSizesOnly };

using PhotoPointsDetector = std::function<Points(const cv::Mat& image)>;

struct RigLoadOptions {
  PhotoPointsDetector detector;  // for photos without a points file; none: they are an error
  PhotoPixels pixels = PhotoPixels::kKept;
};

Rig LoadRig(const std::string& folder, const RigLoadOptions& options = {});

// Expression weights from the named ones: expressions not named get 0, except that when the
// named weights do not sum to 1 the first expression not named takes the rest. RunError
// (message without context) on an unknown name, or when every expression is named and the
// weights do not sum to 1.
std::vector<double> CompleteWeights(const std::vector<std::pair<std::string, double>>& named,
                                    const std::vector<std::string>& expressions);

// The face outline polygon (point indices) of a rig: ibug68's jaw and brows; none for custom
// schemes (callers use the convex hull).
std::vector<int> FaceOutline(const Rig& rig);
// The regions and features of the rig's points.
FaceLayout LayoutOf(const Rig& rig);

// Weight of the ibug68 jaw points (0-16) in fits; the others weigh 1.
inline constexpr double kJawWeight = 0.2;
// Per-point weights for fits: the jaw line follows the silhouette, not fixed skin points (it
// slides as the head turns), so on ibug68 rigs it weighs `jaw_weight`; every other point 1.
std::vector<double> PointWeights(const Rig& rig, double jaw_weight = kJawWeight);
// The expression named "neutral", else the first: the subject's rest face.
int NeutralExpression(const Rig& rig);

// The default rigid points of a scheme: ibug68 the nose bridge and base and the eye corners
// (jaw points slide along the silhouette as the head turns and are never rigid); custom:
// every point.
std::vector<int> DefaultRigidPoints(PointScheme scheme, int n_points);

}  // namespace retarget
