#include "stages/track/cnn_face_detector.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "base/error.h"
#include "base/install_paths.h"

namespace retarget {
namespace {

constexpr int kInputSide = 640;      // the model's fixed input
constexpr double kNmsOverlap = 0.3;  // boxes overlapping more (IoU) are one face

// A named output of the network, [1, cells, values].
const cv::Mat& Output(const std::vector<cv::Mat>& outs, const std::vector<std::string>& names,
                      const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return outs[i];
  throw RunError("the face detector's model has no output " + name);
}

}  // namespace

std::string FaceCnnModelPath() {
  const char* env = std::getenv("RETARGET_FACE_CNN_MODEL");
  return env && *env ? env : DataFile("models/yunet/yunet_n_640_640.onnx", kDefaultFaceCnnModel);
}

CnnFaceDetector::CnnFaceDetector(const std::string& model_path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec))
    throw RunError(model_path + ": no such face detector model (set RETARGET_FACE_CNN_MODEL)");
  try {
    net_ = cv::dnn::readNetFromONNX(model_path);
  } catch (const cv::Exception& e) {
    throw RunError(model_path + ": not a face detector model OpenCV can load (" + e.msg + ")");
  }
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  outputs_ = net_.getUnconnectedOutLayersNames();
  for (int stride : {8, 16, 32})
    for (const char* what : {"cls", "obj", "bbox", "kps"})
      if (std::find(outputs_.begin(), outputs_.end(), fmt::format("{}_{}", what, stride)) ==
          outputs_.end())
        throw RunError(
            fmt::format("{}: not a YuNet model (no output {}_{})", model_path, what, stride));
}

std::vector<CnnFace> CnnFaceDetector::Detect(const cv::Mat& image, double min_score) const {
  if (image.empty()) return {};
  cv::Mat bgr = image;
  if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  // Scaled to fit the square, padded at the right and bottom.
  const double scale = double(kInputSide) / std::max(bgr.cols, bgr.rows);
  cv::Mat canvas(kInputSide, kInputSide, CV_8UC3, cv::Scalar(0, 0, 0)), resized;
  cv::resize(bgr, resized, {}, scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  resized.copyTo(canvas(
      cv::Rect(0, 0, std::min(resized.cols, kInputSide), std::min(resized.rows, kInputSide))));
  std::vector<cv::Mat> outs;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    net_.setInput(cv::dnn::blobFromImage(canvas));  // BGR, 0-255, as the model was trained
    net_.forward(outs, outputs_);
  }
  std::vector<CnnFace> found;
  for (int stride : {8, 16, 32}) {
    const int cols = kInputSide / stride;
    const cv::Mat& cls = Output(outs, outputs_, fmt::format("cls_{}", stride));
    const cv::Mat& obj = Output(outs, outputs_, fmt::format("obj_{}", stride));
    const cv::Mat& box = Output(outs, outputs_, fmt::format("bbox_{}", stride));
    const cv::Mat& kps = Output(outs, outputs_, fmt::format("kps_{}", stride));
    const float *c = cls.ptr<float>(), *o = obj.ptr<float>(), *b = box.ptr<float>(),
                *k = kps.ptr<float>();
    const int cells = static_cast<int>(cls.total());
    for (int i = 0; i < cells; ++i) {
      const double score =
          std::sqrt(std::clamp<double>(c[i], 0, 1) * std::clamp<double>(o[i], 0, 1));
      if (score < min_score) continue;
      const double col = i % cols, row = i / cols;
      const double cx = (col + b[4 * i]) * stride, cy = (row + b[4 * i + 1]) * stride;
      const double w = std::exp(double(b[4 * i + 2])) * stride,
                   h = std::exp(double(b[4 * i + 3])) * stride;
      CnnFace f;
      f.score = score;
      f.box = {(cx - w / 2) / scale, (cy - h / 2) / scale, w / scale, h / scale};
      for (int m = 0; m < 5; ++m)
        f.marks[m] = {(col + k[10 * i + 2 * m]) * stride / scale,
                      (row + k[10 * i + 2 * m + 1]) * stride / scale};
      found.push_back(f);
    }
  }
  std::vector<cv::Rect2d> boxes;
  std::vector<float> scores;
  for (const CnnFace& f : found) boxes.push_back(f.box), scores.push_back(float(f.score));
  std::vector<int> keep;
  cv::dnn::NMSBoxes(boxes, scores, float(min_score), float(kNmsOverlap), keep);
  std::vector<CnnFace> out;
  for (int i : keep) out.push_back(found[i]);
  std::sort(out.begin(), out.end(),
            [](const CnnFace& a, const CnnFace& b) { return a.score > b.score; });
  return out;
}

}  // namespace retarget
