// Faces at any pose: YuNet, the small CNN face detector of libfacedetection (Shiqi Yu et al.),
// run by OpenCV's own DNN module from the ONNX file the project ships
// (models/yunet/yunet_n_640_640.onnx, Apache-2.0, see models/yunet/README.md). dlib's HOG
// detector is frontal: it misses faces turned past about 45 degrees, which this finds; each
// with five points (the eyes' centres, the nose's tip, the mouth's corners).
//
// The network's outputs are decoded here: per stride (8, 16, 32) and cell, a class and an
// objectness score (the face's score is the square root of their product), a box as the
// cell's offset and the exponent of its size, in units of the stride, and the five points as
// offsets from the cell.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <array>
#include <mutex>
#include <string>
#include <vector>

namespace retarget {

// The shipped model (the build's RETARGET_FACE_CNN_MODEL_FILE).
inline constexpr const char* kDefaultFaceCnnModel = RETARGET_FACE_CNN_MODEL_FILE;
// The model to use: $RETARGET_FACE_CNN_MODEL when set and not empty, else the default.
std::string FaceCnnModelPath();

struct CnnFace {
  cv::Rect2d box;                    // image px
  double score = 0;                  // 0..1
  std::array<cv::Point2d, 5> marks;  // image-left eye, image-right eye, nose tip, mouth's corners
};

class CnnFaceDetector {
 public:
  // RunError naming the file when the model is missing or OpenCV cannot load it.
  explicit CnnFaceDetector(const std::string& model_path = FaceCnnModelPath());

  // The faces of an 8-bit BGR or grey image scoring at least `min_score`, best first, after
  // non-maximum suppression. The image is scaled to fit the network's 640 px square.
  std::vector<CnnFace> Detect(const cv::Mat& image, double min_score = 0.6) const;

 private:
  mutable cv::dnn::Net net_;  // forward() is not const; one caller at a time (mutex_)
  mutable std::mutex mutex_;
  std::vector<std::string> outputs_;
};

}  // namespace retarget
