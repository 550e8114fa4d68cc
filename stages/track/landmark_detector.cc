#include "stages/track/landmark_detector.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <mutex>
#include <sstream>

#include "base/error.h"
#include "base/install_paths.h"
#include "stages/track/posed_start.h"
#include "stages/track/shape_model.h"

namespace retarget {

// dlib's frontal face detector, serialized at build time (tools/embed_face_detector.cc).
extern const unsigned char kFrontalFaceDetector[];
extern const std::size_t kFrontalFaceDetectorSize;

struct LandmarkDetector68::Impl {
  // dlib's detector keeps scratch state: one caller at a time.
  mutable std::mutex mutex;
  mutable dlib::frontal_face_detector detector;
  ShapeModel predictor;
  std::unique_ptr<CnnFaceDetector> any_pose;
};

cv::Mat GrayImage(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

cv::Mat OwnedGrayImage(const cv::Mat& image) {
  return image.channels() == 1 ? image.clone() : GrayImage(image);
}

std::string LandmarkModelPath() {
  const char* env = std::getenv("RETARGET_LANDMARK_MODEL");
  return env && *env ? env : kDefaultLandmarkModel;
}

std::string CompiledLandmarkModelPath() {
  return DataFile("shape_predictor_68_face_landmarks.rtsm", RETARGET_COMPILED_SHAPE_MODEL);
}

namespace {

void RequireModelFile(const std::string& model_path) {
  std::error_code ec;
  if (!std::filesystem::exists(model_path, ec))
    throw RunError(model_path +
                   ": the 68-point landmark model is missing (Debian package "
                   "libdlib-data installs it)");
}

}  // namespace

DetectorFuture LoadLandmarkDetectorAsync(const std::string& model_path) {
  RequireModelFile(model_path);
  return std::async(std::launch::async,
                    [model_path]() -> std::shared_ptr<const LandmarkDetector68> {
                      return std::make_shared<LandmarkDetector68>(model_path);
                    })
      .share();
}

LandmarkDetector68::LandmarkDetector68(const std::string& model_path) : impl_(new Impl) {
  RequireModelFile(model_path);
  {
    std::istringstream in(
        std::string(reinterpret_cast<const char*>(kFrontalFaceDetector), kFrontalFaceDetectorSize));
    dlib::deserialize(impl_->detector, in);
  }
  try {
    impl_->predictor = ShapeModel::Load(model_path, CompiledLandmarkModelPath());
  } catch (const std::exception& e) {
    throw RunError(model_path + ": not a usable landmark model: " + e.what());
  }
  if (impl_->predictor.NumParts() != 68)
    throw RunError(model_path + ": the landmark model has " +
                   std::to_string(impl_->predictor.NumParts()) + " points, not 68");
  impl_->any_pose = std::make_unique<CnnFaceDetector>();
}

LandmarkDetector68::~LandmarkDetector68() = default;

std::vector<cv::Rect> LandmarkDetector68::DetectFaces(const cv::Mat& bgr, int max_side,
                                                      Effort effort) const {
  if (bgr.empty()) return {};
  const cv::Mat gray = GrayImage(bgr);
  const double first = std::min(1.0, double(max_side) / std::max(gray.cols, gray.rows));
  std::vector<double> scales{first};
  if (effort == Effort::kHarder) {
    if (first < 1.0) scales.push_back(1.0);
    if (std::max(gray.cols, gray.rows) <= 2000) scales.push_back(2.0);  // small faces
  }
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  for (const double scale : scales) {
    cv::Mat scaled;
    if (scale == 1.0)
      scaled = gray;
    else
      cv::resize(gray, scaled, {}, scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    std::vector<dlib::rectangle> found;
    {
      std::lock_guard lock(impl_->mutex);
      found = impl_->detector(dlib::cv_image<unsigned char>(scaled));
    }
    std::vector<cv::Rect> boxes;
    for (const auto& r : found) {
      const cv::Rect box(cvRound(static_cast<double>(r.left()) / scale),
                         cvRound(static_cast<double>(r.top()) / scale),
                         cvRound(static_cast<double>(r.width()) / scale),
                         cvRound(static_cast<double>(r.height()) / scale));
      if (!(box & frame).empty()) boxes.push_back(box);
    }
    if (boxes.empty()) continue;
    std::sort(boxes.begin(), boxes.end(),
              [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
    return boxes;
  }
  return {};
}

std::vector<CnnFace> LandmarkDetector68::DetectAnyPose(const cv::Mat& image) const {
  return impl_->any_pose->Detect(image);
}

Points LandmarkDetector68::Landmarks(const cv::Mat& bgr, const cv::Rect& box) const {
  return impl_->predictor.Predict(GrayImage(bgr), box);
}

Points LandmarkDetector68::Landmarks(const cv::Mat& bgr, const cv::Rect& box,
                                     const Points& start) const {
  return impl_->predictor.Predict(GrayImage(bgr), box, start);
}

std::optional<Points> LandmarkDetector68::LandmarksFromMarks(const cv::Mat& bgr,
                                                             const CnnFace& face,
                                                             const cv::Vec3d& relation) const {
  const std::optional<Points> posed = PosedMeanFace(face.marks);
  if (!posed) return std::nullopt;
  const Points points = Landmarks(bgr, SeedBoxOf(*posed, relation), *posed);
  if (MarksDisagreement(points, face.marks) > kMarksAgreement) return std::nullopt;
  return points;
}

Points LandmarkDetector68::DetectLargest(const cv::Mat& bgr) const {
  if (const auto boxes = DetectFaces(bgr, 800, Effort::kHarder); !boxes.empty())
    return Landmarks(bgr, boxes.front());
  // A face turned past the frontal detector's reach: the CNN's largest.
  const std::vector<CnnFace> faces = DetectAnyPose(bgr);
  const auto largest = std::max_element(
      faces.begin(), faces.end(),
      [](const CnnFace& a, const CnnFace& b) { return a.box.area() < b.box.area(); });
  if (largest != faces.end())
    if (auto points = LandmarksFromMarks(bgr, *largest, kPhotoBoxRelation)) return *points;
  throw RunError("no face found");
}

}  // namespace retarget
