#include "tests/testing/test_photos.h"

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>

#include "media/image_file.h"
#include "tests/testing/face_generator.h"
#include "tests/testing/helpers.h"

namespace retarget::testing {
namespace fs = std::filesystem;

namespace {

// A second identity for rigs: turned far enough that the photo and its mirror image make
// two distinct poses.
TestPhoto GeneratedPhoto() {
  static const TestPhoto photo = [] {
    TestPhoto p;
    p.image = cv::Mat(480, 480, CV_8UC3, cv::Scalar(150, 160, 170));
    cv::Mat noise(p.image.size(), CV_8UC3);
    cv::RNG rng(11);
    rng.fill(noise, cv::RNG::NORMAL, 0, 4);
    p.image += noise;
    Camera camera;
    camera.scale = 1.7;
    camera.centre = {240, 250};
    p.points = FaceGenerator(11).Render(p.image, {-25, -4, 2}, {{"neutral", 1.0}}, camera);
    return p;
  }();
  return photo;
}

// The shipped portrait on the left of a wider picture, a generated face of about its size
// on the right.
TestPhoto TwoFaces(const TestPhoto& portrait) {
  TestPhoto p;
  p.image = cv::Mat(portrait.image.rows, portrait.image.cols * 2 - 64, CV_8UC3,
                    cv::Scalar(185, 190, 195));
  portrait.image.copyTo(p.image(cv::Rect(0, 0, portrait.image.cols, portrait.image.rows)));
  Camera camera;
  camera.scale = 0.75;
  camera.centre = {portrait.image.cols + 190.0, 190};
  FaceGenerator(5).Render(p.image, {12, 0, -3}, {{"neutral", 1.0}}, camera);
  p.points = portrait.points;
  return p;
}

}  // namespace

std::string ResearchFacesDir() { return SharedDir() + "/data/faces"; }
std::string ResearchVideosDir() { return SharedDir() + "/data/video"; }
bool HaveResearchFaces() { return fs::exists(ResearchFacesDir() + "/image_0010.pts"); }
bool HaveResearchVideos() { return fs::exists(ResearchVideosDir() + "/d10.mp4"); }

TestPhoto LoadTestPhoto(const std::string& name) {
  if (name == kGeneratedPhoto) return GeneratedPhoto();
  if (name == kTwoFacesPhoto) return TwoFaces(LoadTestPhoto(kShippedPhoto));
  const fs::path shipped = fs::path(SourceDir()) / "tests" / "data" / name;
  const bool is_shipped = fs::exists(shipped);
  const fs::path file = is_shipped ? shipped : fs::path(ResearchFacesDir()) / name;
  INFO(file.string());
  REQUIRE(fs::exists(file));
  TestPhoto photo;
  photo.image = ReadImageFile(file.string());
  fs::path pts = file;
  pts.replace_extension(".pts");
  // Shipped points are 0-based; the research annotations are 300-W files, 1-based.
  photo.points = ReadPts(pts.string(), is_shipped ? 0 : 1);
  return photo;
}

std::vector<std::string> RealPhotos() {
  std::vector<std::string> names{kShippedPhoto};
  if (HaveResearchFaces())
    for (const char* n : {"image_0010.png", "breakingbad.jpg", "takeo.ppm", "einstein.jpg"})
      names.push_back(n);
  return names;
}

std::vector<std::string> TwoFacePhotos() {
  std::vector<std::string> names{kTwoFacesPhoto};
  if (HaveResearchFaces()) names.push_back("breakingbad.jpg");
  return names;
}

void ReportSkipped(const std::string& reason) {
  std::printf("SKIPPED: %s\n", reason.c_str());
  std::fflush(stdout);
}

}  // namespace retarget::testing
