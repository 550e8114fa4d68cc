#include "tests/testing/synthetic_rig.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <set>
#include <sstream>

#include "stages/rig/mean_face.h"

namespace retarget::testing {

std::vector<cv::Point3d> ExpressionFace(const std::string& expression) {
  std::vector<cv::Point3d> f = Ibug68MeanFace();
  if (expression == "smile") {
    for (int k : {48, 60}) f[k] += cv::Point3d(-5, -4, 2);
    for (int k : {54, 64}) f[k] += cv::Point3d(5, -4, 2);
    for (int k : {49, 59, 61, 67}) f[k] += cv::Point3d(-2, -2, 1);
    for (int k : {53, 55, 63, 65}) f[k] += cv::Point3d(2, -2, 1);
  } else if (expression == "open") {
    for (int k : {55, 56, 57, 58, 59, 65, 66, 67}) f[k] += cv::Point3d(0, 12, 0);
    for (int k = 5; k <= 11; ++k) f[k] += cv::Point3d(0, 10, 0);
  } else if (expression == "brows") {
    for (int k = 17; k <= 26; ++k) f[k] += cv::Point3d(0, -6, 0);
  } else if (expression == "knit") {  // a frown: the brows' inner ends together and down
    f[21] += cv::Point3d(4, 3, 0), f[22] += cv::Point3d(-4, 3, 0);
    f[20] += cv::Point3d(2, 1.5, 0), f[23] += cv::Point3d(-2, 1.5, 0);
  } else if (expression == "blink") {  // the upper lids down onto the lower ones
    for (const auto& [upper, lower] : {std::pair<int, int>{37, 41}, {38, 40}, {43, 47}, {44, 46}})
      f[upper] += cv::Point3d(0, f[lower].y - f[upper].y - 0.3, 0);
  }
  return f;
}

Points ProjectFace(const std::vector<cv::Point3d>& face, const HeadAngles& pose, double scale,
                   cv::Point2d centre) {
  const cv::Matx33d r = RotationFromAngles(pose);
  Points out;
  for (const auto& p : face) {
    const cv::Vec3d c = r * cv::Vec3d(p.x, p.y, p.z);
    out.emplace_back(scale * c[0] + centre.x, scale * c[1] + centre.y);
  }
  return out;
}

double MaxError(const Points& a, const Points& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, cv::norm(a[i] - b[i]));
  return worst;
}

std::vector<Points> WriteSyntheticRig(const std::filesystem::path& folder,
                                      const std::vector<SyntheticPhoto>& photos,
                                      const std::string& extra_yaml, cv::Size size, double scale) {
  std::filesystem::create_directories(folder);
  std::vector<std::string> expressions;
  std::set<std::string> seen;
  for (const auto& p : photos)
    if (seen.insert(p.expression).second) expressions.push_back(p.expression);
  std::ofstream yaml(folder / "rig.yaml");
  yaml << "version: 1\nscheme: ibug68\npoints_origin: 0\ntriangles: auto\nexpressions: [";
  for (size_t i = 0; i < expressions.size(); ++i) yaml << (i ? ", " : "") << expressions[i];
  yaml << "]\nimages:\n";
  std::vector<Points> written;
  for (const auto& p : photos) {
    yaml << "  - {file: " << p.file << ", expression: " << p.expression << "}\n";
    const Points pts = ProjectFace(ExpressionFace(p.expression), p.pose, scale,
                                   {size.width / 2.0, size.height / 2.0});
    cv::Mat image(size, CV_8UC3, cv::Scalar(90, 110, 130));
    cv::randu(image, cv::Scalar(60, 80, 100), cv::Scalar(140, 160, 190));
    for (size_t k = 0; k < pts.size(); ++k)
      cv::circle(image, pts[k], 2, cv::Scalar(20, 20, 200 - 2.0 * double(k)), -1);
    cv::imwrite((folder / p.file).string(), image);
    WritePts((folder / std::filesystem::path(p.file).stem()).string() + ".pts", pts, 0);
    written.push_back(pts);
  }
  yaml << extra_yaml;
  return written;
}

void PaintSmoothFaces(const std::filesystem::path& folder,
                      const std::vector<SyntheticPhoto>& photos, const std::vector<Points>& points,
                      const std::vector<cv::Scalar>& tints, cv::Size size) {
  const auto polygon = [](const Points& p, int from, int to) {
    std::vector<cv::Point> poly;
    for (int k = from; k < to; ++k) poly.emplace_back(cvRound(p[k].x), cvRound(p[k].y));
    return std::vector<std::vector<cv::Point>>{poly};
  };
  for (size_t i = 0; i < photos.size(); ++i) {
    cv::Mat image(size, CV_8UC3);
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x)
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(100 + y / 8), uchar(130 + x / 8), 190);
    if (i < tints.size()) image += tints[i];
    const Points& p = points[i];
    for (int eye : {36, 42})
      cv::circle(image, (p[eye] + p[eye + 3]) * 0.5, 6, {60, 40, 30}, -1, cv::LINE_AA);
    cv::fillPoly(image, polygon(p, 48, 60), {60, 60, 170}, cv::LINE_AA);
    if (photos[i].expression == "open")
      cv::fillPoly(image, polygon(p, 60, 68), {215, 220, 225}, cv::LINE_AA);
    cv::imwrite((folder / photos[i].file).string(), image);
  }
}

void MakeCustomScheme(const std::filesystem::path& folder) {
  const auto path = folder / "rig.yaml";
  std::stringstream text;
  text << std::ifstream(path).rdbuf();
  std::string yaml = text.str();
  const std::string from = "scheme: ibug68", to = "scheme: custom";
  yaml.replace(yaml.find(from), from.size(), to);
  std::ofstream(path) << yaml;
}

std::filesystem::path WriteTwoPhotoCustomRig(const std::filesystem::path& folder) {
  WriteSyntheticRig(folder, {{"a.png", "neutral", {-20, 0, 0}}, {"b.png", "neutral", {20, 0, 0}}});
  MakeCustomScheme(folder);
  return folder;
}

TwoPoseSubject::TwoPoseSubject() {
  WriteSyntheticRig(dir.path() / "rig", TwoPoseRig());
  rig = LoadRig((dir.path() / "rig").string());
  model = PrepareRig(rig);
  synthesizer = std::make_unique<FaceSynthesizer>(rig, model, SynthesizeOptions{});
}

std::vector<SyntheticPhoto> TwoPoseRig() {
  return {{"neutral_left.png", "neutral", {-20, 0, 0}},
          {"neutral_right.png", "neutral", {20, 0, 0}},
          {"smile_left.png", "smile", {-20, 0, 0}},
          {"smile_right.png", "smile", {20, 0, 0}}};
}

}  // namespace retarget::testing
