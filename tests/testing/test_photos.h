// The annotated photos the tests use, by name:
// - "astronaut.png": a real portrait shipped with the project (tests/data, public domain);
// - "generated.png": a face drawn by the synthetic generator, turned 25 degrees, with its
//   exact points (a second identity that needs no file);
// - "two_faces.png": the shipped portrait with a generated face beside it, the points the
//   portrait's (for tracks that must stay on one person);
// - any other name: a research photo of ../shared/data/faces (300-W points), which is not
//   shipped. Tests that need one check HaveResearchFaces() first (SKIP_WITHOUT_RESEARCH_FACES).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "stages/rig/pts_io.h"

namespace retarget::testing {

inline constexpr const char* kShippedPhoto = "astronaut.png";
inline constexpr const char* kGeneratedPhoto = "generated.png";
inline constexpr const char* kTwoFacesPhoto = "two_faces.png";

struct TestPhoto {
  cv::Mat image;  // 8-bit BGR
  Points points;  // 68, pixel centres at integers
};

// The photo and its points; fails the test (REQUIRE) when they cannot be read.
TestPhoto LoadTestPhoto(const std::string& name);

// ../shared/data/faces and ../shared/data/video, beside the repository, when present.
bool HaveResearchFaces();
bool HaveResearchVideos();
std::string ResearchFacesDir();
std::string ResearchVideosDir();

// The real annotated photos at hand: the shipped one, then the research ones when present.
std::vector<std::string> RealPhotos();
// Photos of two people, the points on one: the shipped composite, and the research photo of
// two men when present.
std::vector<std::string> TwoFacePhotos();

// Prints "SKIPPED: <reason>" on stdout, which CTest reports as a skipped test.
void ReportSkipped(const std::string& reason);

}  // namespace retarget::testing

// At the top of a test case that needs research data: without it the test is reported
// skipped, with the reason, and returns.
#define SKIP_UNLESS(have, reason)                 \
  do {                                            \
    if (!(have)) {                                \
      ::retarget::testing::ReportSkipped(reason); \
      return;                                     \
    }                                             \
  } while (0)
#define SKIP_WITHOUT_RESEARCH_FACES()                   \
  SKIP_UNLESS(::retarget::testing::HaveResearchFaces(), \
              "needs the research photos of ../shared/data/faces, which are not shipped")
#define SKIP_WITHOUT_RESEARCH_VIDEOS()                   \
  SKIP_UNLESS(::retarget::testing::HaveResearchVideos(), \
              "needs the real performers' clips of ../shared/data/video, which are not shipped")
