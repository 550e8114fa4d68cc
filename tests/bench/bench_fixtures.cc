// Makes the benchmarks' inputs from ../shared/data/faces (never shipped):
//   bench_fixtures clip OUT.mp4 PHOTO FRAMES WIDTH HEIGHT FACE_PX   a moving real face, with sound
//   bench_fixtures mirror-rig DIR PHOTO                             a two-photo rig of one photo
//   bench_fixtures bench-rig DIR NAME        a rig of the quality benches (bench_cases.h), by hand
//   bench_fixtures turning-clip OUT.mp4 SPEC FRAMES   the generated head turning (yaw=60,
//                                                     pitch=-35; turning_head.h), 720p 30 fps
// The test helpers check with Catch, so the work runs as one test case (catch_runner.h).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/testing/bench_cases.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/helpers.h"
#include "tests/testing/moving_face.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/turning_head.h"

namespace {
std::vector<std::string> g_args;
}

TEST_CASE("bench fixtures") {
  using namespace retarget::testing;
  const auto& a = g_args;
  if (a.size() == 7 && a[0] == "clip") {
    MovingFaceOptions o;
    o.photo = a[2];
    o.size = {std::stoi(a[4]), std::stoi(a[5])};
    o.face_px = std::stod(a[6]);
    WriteMovingFaceClip(a[1], o, std::stoi(a[3]));
  } else if (a.size() == 3 && a[0] == "mirror-rig") {
    WriteMirrorRig(a[1], a[2]);
  } else if (a.size() == 3 && a[0] == "bench-rig") {
    TempDir dir;
    std::filesystem::copy(BenchRig(dir, a[2]), a[1], std::filesystem::copy_options::recursive);
  } else if (a.size() == 3 && a[0] == "bench-clip") {
    TempDir dir;
    std::filesystem::copy_file(GeneratedClip(dir, a[2]).video, a[1],
                               std::filesystem::copy_options::overwrite_existing);
  } else if (a.size() == 4 && a[0] == "turning-clip") {
    const int frames = std::stoi(a[3]);
    const TurningHead head(a[2], frames);
    WriteClip(a[1], frames, 30, [&](int t) {
      retarget::Points truth;
      return head.Frame(t, &truth);
    });
  } else {
    FAIL(
        "usage: bench_fixtures clip OUT PHOTO FRAMES W H FACE_PX | mirror-rig DIR PHOTO | "
        "bench-rig DIR NAME | bench-clip OUT NAME | turning-clip OUT SPEC FRAMES");
  }
}

int main(int argc, char** argv) {
  g_args.assign(argv + 1, argv + argc);
  return retarget::testing::RunTestCases(argv[0]);
}
