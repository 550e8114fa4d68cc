#include "media/image_file.h"

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <iterator>

#include "media/image_io.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using namespace testing;

namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// A JPEG with an EXIF block (APP1) saying `orientation`, inserted after its start marker.
std::string WithExifOrientation(const std::string& jpeg, int orientation) {
  const unsigned char tiff[] = {'I',
                                'I',
                                42,
                                0,
                                8,
                                0,
                                0,
                                0,  // little-endian, IFD at 8
                                1,
                                0,  // one entry
                                0x12,
                                0x01,
                                3,
                                0,
                                1,
                                0,
                                0,
                                0,  // Orientation, SHORT, count 1
                                static_cast<unsigned char>(orientation),
                                0,
                                0,
                                0,  // the value
                                0,
                                0,
                                0,
                                0};  // no next IFD
  std::string app1 = std::string("Exif\0\0", 6) + std::string(std::begin(tiff), std::end(tiff));
  const size_t length = app1.size() + 2;
  app1 = std::string{char(0xFF), char(0xE1), char(length >> 8), char(length & 0xFF)} + app1;
  return jpeg.substr(0, 2) + app1 + jpeg.substr(2);
}

}  // namespace

TEST_CASE("Photos are read through FFmpeg as upright 8-bit BGR", "[image_file]") {
  const cv::Mat photo = LoadTestPhoto(kShippedPhoto).image;
  REQUIRE(photo.type() == CV_8UC3);
  REQUIRE(photo.cols > 100);
  const TempDir dir;

  SECTION("lossless formats give back the very pixels") {
    for (const char* name : {"copy.png", "copy.bmp", "copy.tiff", "copy.ppm"}) {
      INFO(name);
      REQUIRE(WriteImageFile(dir / name, photo));
      const cv::Mat back = ReadImageFile(dir / name);
      REQUIRE(back.size() == photo.size());
      CHECK(cv::norm(back, photo, cv::NORM_INF) == 0);
    }
    cv::Mat grey;
    cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
    REQUIRE(WriteImageFile(dir / "grey.png", grey));
    const cv::Mat grey_back = ReadImageFile(dir / "grey.png");
    REQUIRE(grey_back.type() == CV_8UC3);
    cv::Mat expected;
    cv::cvtColor(grey, expected, cv::COLOR_GRAY2BGR);
    CHECK(cv::norm(grey_back, expected, cv::NORM_INF) == 0);
  }

  SECTION("JPEG and WebP within a lossy codec's error; JPEG turned as its EXIF orientation says") {
    REQUIRE(WriteImageFile(dir / "plain.jpg", photo));
    const cv::Mat plain = ReadImageFile(dir / "plain.jpg");
    REQUIRE(plain.size() == photo.size());
    CHECK(cv::norm(plain, photo, cv::NORM_L1) / double(photo.total() * 3) < 4.0);
    REQUIRE(WriteImageFile(dir / "lossy.webp", photo));
    const cv::Mat webp = ReadImageFile(dir / "lossy.webp");
    REQUIRE(webp.size() == photo.size());
    CHECK(cv::norm(webp, photo, cv::NORM_L1) / double(photo.total() * 3) < 4.0);
    const std::string jpeg = ReadBytes(dir / "plain.jpg");
    // What each orientation asks, as a transform of the stored picture.
    auto expected = [&](int orientation) {
      cv::Mat m = plain.clone();
      if (orientation >= 5) cv::transpose(m, m);
      if (orientation == 2 || orientation == 6) cv::flip(m, m, 1);
      if (orientation == 3 || orientation == 7) cv::flip(m, m, -1);
      if (orientation == 4 || orientation == 8) cv::flip(m, m, 0);
      return m;
    };
    for (int orientation = 1; orientation <= 8; ++orientation) {
      INFO("orientation " << orientation);
      // (Appended, not "o" + ... + ".jpg": GCC 12 warns wrongly of an overflow there.)
      std::string name = "o";
      name += std::to_string(orientation);
      name += ".jpg";
      const std::string path = dir / name;
      WriteBytes(path, WithExifOrientation(jpeg, orientation));
      const cv::Mat turned = ReadImageFile(path);
      const cv::Mat want = expected(orientation);
      REQUIRE(turned.size() == want.size());
      CHECK(cv::norm(turned, want, cv::NORM_INF) == 0);
    }
    cv::Mat clockwise;  // 6 is the usual phone photo held upright: turned 90 degrees clockwise
    cv::rotate(plain, clockwise, cv::ROTATE_90_CLOCKWISE);
    CHECK(cv::norm(ReadImageFile(dir / "o6.jpg"), clockwise, cv::NORM_INF) == 0);
  }

  SECTION("what is not a still image reads as nothing") {
    CHECK(ReadImageFile(dir / "missing.png").empty());
    WriteBytes(dir / "text.png", "this is not a picture\n");
    CHECK(ReadImageFile(dir / "text.png").empty());
    WriteBytes(dir / "notes.txt", "an ordinary text file, which FFmpeg would show as a terminal\n");
    CHECK(ReadImageFile(dir / "notes.txt").empty());
    REQUIRE(WriteImageFile(dir / "whole.png", photo));
    const std::string png = ReadBytes(dir / "whole.png");
    WriteBytes(dir / "cut.png", png.substr(0, png.size() / 3));
    CHECK(ReadImageFile(dir / "cut.png").empty());
    const std::string clip = dir / "clip.mp4";
    Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.2", "-c:v", "libx264",
            clip});
    CHECK(ReadImageFile(clip).empty());
  }
}

}  // namespace retarget
