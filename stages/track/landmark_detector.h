// dlib's HOG face detector and 68-point shape predictor (the iBUG 300-W markup), on OpenCV
// images. The model file comes from Debian's libdlib-data; nothing is downloaded.
#pragma once

#include <opencv2/core.hpp>

#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stages/rig/pts_io.h"
#include "stages/track/cnn_face_detector.h"

namespace retarget {

// libdlib-data's model (the build's RETARGET_LANDMARK_MODEL_FILE).
inline constexpr const char* kDefaultLandmarkModel = RETARGET_LANDMARK_MODEL_FILE;

// The model to use: $RETARGET_LANDMARK_MODEL when set and not empty, else the default.
std::string LandmarkModelPath();
// Where the build put the default model compiled for mapping (ShapeModel::Load).
std::string CompiledLandmarkModelPath();

// 8-bit grey of a BGR, BGRA or grey image (a grey one is returned as it is, sharing its
// pixels).
cv::Mat GrayImage(const cv::Mat& image);
// The same, never sharing the image's pixels: for grey images kept past the caller's frame.
cv::Mat OwnedGrayImage(const cv::Mat& image);

class LandmarkDetector68;
using DetectorFuture = std::shared_future<std::shared_ptr<const LandmarkDetector68>>;

// Loads the models on another thread (a quarter of a second: the predictor is 100 MB) so
// that other set-up runs meanwhile; a missing file is a RunError now, an unusable one when the
// future is read.
DetectorFuture LoadLandmarkDetectorAsync(const std::string& model_path = LandmarkModelPath());

// Images are 8-bit BGR, BGRA or grey (grey is used as it is: pass it when you have it).
class LandmarkDetector68 {
 public:
  // RunError naming the file when the model is missing or unreadable.
  explicit LandmarkDetector68(const std::string& model_path = LandmarkModelPath());
  ~LandmarkDetector68();
  LandmarkDetector68(const LandmarkDetector68&) = delete;
  LandmarkDetector68& operator=(const LandmarkDetector68&) = delete;

  // Face boxes, largest first, in the image's pixels. Detection runs on the image scaled so
  // its longer side is at most `max_side` px (HOG finds faces of ~80 px and more); with
  // Effort::kHarder, when that finds nothing, again at full size and at twice the size.
  enum class Effort { kOnce, kHarder };
  std::vector<cv::Rect> DetectFaces(const cv::Mat& bgr, int max_side = 800,
                                    Effort effort = Effort::kOnce) const;
  // The 68 points of the face in `box`, at sub-pixel precision (pixel centres at integers).
  Points Landmarks(const cv::Mat& bgr, const cv::Rect& box) const;
  // The same, the cascade started from `start` (image px) instead of its frontal mean shape.
  Points Landmarks(const cv::Mat& bgr, const cv::Rect& box, const Points& start) const;
  // Faces at any pose (YuNet, cnn_face_detector.h), best first, with their five points: where
  // the frontal detector finds none. About 50 ms a frame on two cores: for starting a track.
  std::vector<CnnFace> DetectAnyPose(const cv::Mat& image) const;
  // The 68 points of a face the CNN detector found, the cascade started from the mean face
  // posed by its five points in the box `relation` places about it (posed_start.h): a turned
  // face's box alone would start it frontal. None when no pose fits the five, or the points'
  // features leave them.
  std::optional<Points> LandmarksFromMarks(const cv::Mat& bgr, const CnnFace& face,
                                           const cv::Vec3d& relation) const;
  // The 68 points of the largest face, trying harder, and where the frontal detector finds
  // none (a face turned past about 45 degrees), the CNN's; RunError "no face found" when
  // there is none.
  Points DetectLargest(const cv::Mat& bgr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace retarget
