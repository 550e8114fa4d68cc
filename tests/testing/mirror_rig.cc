// Kept apart from synthetic_rig.cc: it reads test photos, which needs Catch.
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "tests/testing/synthetic_rig.h"

#include "media/image_io.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {

Points MirrorIbug68(const Points& points, int width) {
  static const int partner[68] = {
      16, 15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4,  3,  2,  1,  0,  26, 25, 24, 23, 22, 21,
      20, 19, 18, 17, 27, 28, 29, 30, 35, 34, 33, 32, 31, 45, 44, 43, 42, 47, 46, 39, 38, 37, 36,
      41, 40, 54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55, 64, 63, 62, 61, 60, 67, 66, 65};
  Points out(68);
  for (int k = 0; k < 68; ++k)
    out[k] = {double(width - 1) - points[partner[k]].x, points[partner[k]].y};
  return out;
}

std::filesystem::path WriteMirrorRig(const std::filesystem::path& folder,
                                     const std::string& photo) {
  std::filesystem::create_directories(folder);
  const TestPhoto test_photo = LoadTestPhoto(photo);
  const cv::Mat& image = test_photo.image;
  const Points& points = test_photo.points;
  cv::Mat mirrored;
  cv::flip(image, mirrored, 1);
  WriteImageFile((folder / "a.png").string(), image);
  WriteImageFile((folder / "b.png").string(), mirrored);
  WritePts((folder / "a.pts").string(), points, 0);
  WritePts((folder / "b.pts").string(), MirrorIbug68(points, image.cols), 0);
  std::ofstream(folder / "rig.yaml") << "version: 1\nscheme: ibug68\npoints_origin: 0\n"
                                        "expressions: [neutral]\nimages:\n"
                                        "  - {file: a.png, expression: neutral}\n"
                                        "  - {file: b.png, expression: neutral}\n";
  return folder;
}

}  // namespace retarget::testing
