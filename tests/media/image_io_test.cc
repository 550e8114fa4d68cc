#include "media/image_io.h"

#include <catch2/catch.hpp>

#include "media/image_file.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using namespace testing;

TEST_CASE("Images are written through OpenCV's codecs, loaded when first used", "[image_io]") {
  const cv::Mat photo = LoadTestPhoto(kShippedPhoto).image;
  REQUIRE(photo.type() == CV_8UC3);
  const TempDir dir;
  REQUIRE(WriteImageFile(dir / "copy.png", photo));
  CHECK(cv::norm(ReadImageFile(dir / "copy.png"), photo, cv::NORM_INF) == 0);
  CHECK_THROWS(WriteImageFile(dir / "copy.unknown-format", photo));
}

TEST_CASE(
    "The program does not link OpenCV's image codecs (they cost a fifth of a second at "
    "every start)",
    "[image_io]") {
  const CommandResult r = RunCommand({"readelf", "-d", RetargetBinary()});
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("NEEDED") != std::string::npos);
  CHECK(r.out.find("imgcodecs") == std::string::npos);
}

}  // namespace retarget
