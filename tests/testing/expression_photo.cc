#include "tests/testing/expression_photo.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>

#include "face/face_layout.h"
#include "media/image_io.h"
#include "stages/rig/factorization.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/pts_io.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/texture_mapper.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget::testing {

namespace {

// The inside of an open mouth: a band of upper teeth under the upper lip, shadow below.
void PaintMouth(cv::Mat& image, const Points& p, const FaceLayout& l) {
  std::vector<cv::Point> polygon;
  for (int k : l.inner_lips) polygon.emplace_back(cvRound(p[k].x), cvRound(p[k].y));
  cv::Mat mask = cv::Mat::zeros(image.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, 255, cv::LINE_AA);
  const double top = p[l.lip_centres[0]].y, bottom = p[l.lip_centres[1]].y;
  cv::Mat inside(image.size(), CV_8UC3);
  for (int y = 0; y < image.rows; ++y) {
    const double t = (y - top) / std::max(1.0, bottom - top);
    const cv::Vec3b colour = t < 0.3 ? cv::Vec3b(190, 200, 212) : cv::Vec3b(22, 18, 40);
    for (int x = 0; x < image.cols; ++x) inside.at<cv::Vec3b>(y, x) = colour;
  }
  cv::GaussianBlur(inside, inside, {0, 0}, 1.5);
  inside.copyTo(image, mask);
}

}  // namespace

TestPhoto WithExpression(const TestPhoto& photo, const std::string& expression) {
  if (expression == "neutral") return photo;
  // The generator's expression offsets (mm, head frame) in the photo: the similarity of the
  // mean face's front view onto the photo's points.
  const auto neutral = ExpressionFace("neutral"), moved = ExpressionFace(expression);
  std::vector<cv::Point2f> from, to;
  for (int k = 17; k < 68; ++k)
    from.emplace_back(float(neutral[k].x), float(neutral[k].y)),
        to.emplace_back(float(photo.points[k].x), float(photo.points[k].y));
  const cv::Mat sim = cv::estimateAffinePartial2D(from, to);
  TestPhoto out = photo;
  for (int k = 0; k < 68; ++k) {
    const cv::Point3d d = moved[k] - neutral[k];
    out.points[k] += cv::Point2d(sim.at<double>(0, 0) * d.x + sim.at<double>(0, 1) * d.y,
                                 sim.at<double>(1, 0) * d.x + sim.at<double>(1, 1) * d.y);
  }
  const FaceLayout layout = Ibug68Layout();
  const Points open = WithMouthOpen(photo.points, LipPairs(layout), layout.outer_lip_centres[0],
                                    layout.outer_lip_centres[1]);
  const auto mesh = WithMouthMesh(AutoTriangles(open, layout.outline), layout, open);
  const TextureMapper mapper({{photo.image, photo.points}}, mesh);
  const SynthesizedFace face =
      mapper.Synthesize({out.points, {}, {{0, 1.0}}, photo.image.size(), false});
  face.bgr.copyTo(out.image(face.roi), face.mask);
  if (expression == "open") PaintMouth(out.image, out.points, layout);
  return out;
}

std::string WritePhotoExpressionRig(const std::string& folder, const std::string& photo,
                                    const std::vector<std::string>& expressions,
                                    bool with_mirrors) {
  namespace fs = std::filesystem;
  fs::create_directories(folder);
  const TestPhoto base = LoadTestPhoto(photo);
  std::ofstream yaml(fs::path(folder) / "rig.yaml");
  yaml << "version: 1\nscheme: ibug68\npoints_origin: 0\nexpressions: [";
  for (size_t e = 0; e < expressions.size(); ++e) yaml << (e ? ", " : "") << expressions[e];
  yaml << "]\nimages:\n";
  for (const auto& expression : expressions) {
    const TestPhoto p = WithExpression(base, expression);
    cv::Mat mirrored;
    cv::flip(p.image, mirrored, 1);
    for (const auto& [name, image, points] :
         {std::tuple{expression + "_a", p.image, p.points},
          std::tuple{expression + "_b", mirrored, MirrorIbug68(p.points, p.image.cols)}}) {
      if (!with_mirrors && name != expression + "_a") continue;
      WriteImageFile((fs::path(folder) / (name + ".png")).string(), image);
      WritePts((fs::path(folder) / (name + ".pts")).string(), points, 0);
      yaml << "  - {file: " << name << ".png, expression: " << expression << "}\n";
    }
  }
  return folder;
}

}  // namespace retarget::testing
