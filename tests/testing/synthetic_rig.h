// Synthetic rigs with exact points: the ibug68 mean face, deformed per expression, seen
// under scaled orthographic projection at known poses, written as a rig folder.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "face/head_pose.h"
#include "stages/rig/pts_io.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"
#include "stages/synthesize/face_synthesizer.h"
#include "tests/testing/helpers.h"

namespace retarget::testing {

// The mean face with an expression applied: "neutral", "smile" (mouth corners out and up),
// "open" (jaw and lower lip down), "brows" (brows up), "knit" (the brows' inner ends together
// and down, a frown), "blink" (upper lids down to the lower).
std::vector<cv::Point3d> ExpressionFace(const std::string& expression);

// Scaled orthographic projection: scale px per mm, the head centre at `centre`.
Points ProjectFace(const std::vector<cv::Point3d>& face, const HeadAngles& pose, double scale,
                   cv::Point2d centre);

// docs/quality.md: what a rigid orthographic rig's exact points are reproduced within, in px.
inline constexpr double kExactPx = 0.05;

// The largest distance between corresponding points of a and b.
double MaxError(const Points& a, const Points& b);

struct SyntheticPhoto {
  std::string file;        // e.g. "neutral_left.png"
  std::string expression;  // one of ExpressionFace's
  HeadAngles pose;
};

// Writes rig.yaml (with `extra_yaml` appended), each photo as an image of `size` with the
// face drawn and its .pts (points_origin 0). Returns the points written, per photo.
std::vector<Points> WriteSyntheticRig(const std::filesystem::path& folder,
                                      const std::vector<SyntheticPhoto>& photos,
                                      const std::string& extra_yaml = "",
                                      cv::Size size = {320, 320}, double scale = 1.6);

// Rewrites each photo of a synthetic rig (as WriteSyntheticRig wrote it at `size`, `points`
// its return) with a smooth face a small move of the points changes little: skin shaded across
// the image, tinted per photo by `tints` (BGR offsets; empty: none) so the photos can be told
// apart in what is drawn from them, dark eyes, red lips and, for the expression "open", pale
// teeth inside the lips.
void PaintSmoothFaces(const std::filesystem::path& folder,
                      const std::vector<SyntheticPhoto>& photos, const std::vector<Points>& points,
                      const std::vector<cv::Scalar>& tints = {}, cv::Size size = {320, 320});

// The rig at `folder` re-declared as `scheme: custom` (its 68 points without iBUG's meaning:
// no mean face, no features, every point rigid).
void MakeCustomScheme(const std::filesystem::path& folder);

// A rig of two neutral photos at yaw -20 and +20 in scheme custom (the paper's own case:
// two views and nothing else); returns the folder.
std::filesystem::path WriteTwoPhotoCustomRig(const std::filesystem::path& folder);

// A two-poses-per-expression rig of neutral and smile at yaw -20 and +20.
std::vector<SyntheticPhoto> TwoPoseRig();

// TwoPoseRig written to a temporary folder, loaded, prepared and ready to draw: what the
// stage adapters' tests start from.
struct TwoPoseSubject {
  TwoPoseSubject();
  TempDir dir;
  Rig rig;
  RigModel model;
  std::unique_ptr<FaceSynthesizer> synthesizer;
  const std::vector<double> neutral{1, 0};  // the weights of its neutral expression
};

}  // namespace retarget::testing

namespace retarget::testing {

// A two-photo, one-expression ("neutral") rig made from one turned test photo
// (test_photos.h: "generated.png", or a research photo such as "image_0010.png"): the photo
// and its mirror image, a face turned one way and the other. Returns the folder.
std::filesystem::path WriteMirrorRig(const std::filesystem::path& folder, const std::string& photo);

}  // namespace retarget::testing
