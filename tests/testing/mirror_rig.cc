// Kept apart from synthetic_rig.cc: it reads test photos, which needs Catch.
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "face/face_layout.h"
#include "tests/testing/synthetic_rig.h"

#include "media/image_io.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {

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
