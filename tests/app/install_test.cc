// `cmake --install` into a temporary prefix: the executable runs the example from there,
// reading the data installed beside it (not the build tree's), with its man page.
#include <catch2/catch.hpp>

#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

TEST_CASE("An installed retarget runs the example from its prefix, its data beside it",
          "[install]") {
  TempDir dir;
  const std::string build = fs::path(RetargetBinary()).parent_path().string();
  const std::string prefix = dir / "prefix";
  const CommandResult install = RunCommand({"cmake", "--install", build, "--prefix", prefix});
  INFO(install.out << install.err);
  REQUIRE(install.exit_code == 0);
  for (const char* file :
       {"bin/retarget", "share/man/man1/retarget.1.gz", "share/retarget/default.yaml",
        "share/retarget/models/yunet/LICENSE", "share/doc/retarget/README.md",
        "share/doc/retarget/docs/command-line.md"})
    CHECK(fs::exists(fs::path(prefix) / file));
  const CommandResult run = RunCommand({prefix + "/bin/retarget", "-v", "--input",
                                        SourceDir() + "/examples/reference.mp4", "--rig",
                                        SourceDir() + "/examples/subject", "-o", dir / "out.mp4"});
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  // Its own copies of the shipped models, found from where it runs.
  CHECK(run.err.find("compiled " + prefix +
                     "/share/retarget/shape_predictor_68_face_landmarks.rtsm") !=
        std::string::npos);
  CHECK(run.err.find("face detector " + prefix + "/share/retarget/models/yunet/") !=
        std::string::npos);
  CHECK(Probe(dir / "out.mp4").frame_times.size() ==
        Probe(SourceDir() + "/examples/reference.mp4").frame_times.size());
}

}  // namespace retarget
