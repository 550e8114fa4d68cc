// rig.yaml loading and rig preparation (factorization, mesh, bases), with the fuzzed text as
// the rig.yaml of a folder whose photos are small generated images carrying the bundled
// example's points (scaled to them), named as the example names them.
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "fuzz/fuzz_util.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"
#include "stages/rig/triangulation.h"

namespace {
namespace fs = std::filesystem;

const fs::path& RigFolder() {
  static const fs::path folder = [] {
    const fs::path out = retarget::fuzz::ScratchDir() / "rig";
    fs::create_directories(out);
    const fs::path example = fs::path(RETARGET_SOURCE_DIR) / "examples" / "subject";
    constexpr int kSide = 96;
    for (const auto& e : fs::directory_iterator(example)) {
      if (e.path().extension() != ".png") continue;
      const cv::Mat photo = cv::imread(e.path().string());
      const fs::path pts = fs::path(e.path()).replace_extension(".pts");
      retarget::Points points = retarget::ReadPts(pts.string(), 0);
      const double scale = double(kSide - 1) / std::max(photo.cols, photo.rows);
      for (auto& p : points) p *= scale;
      cv::Mat small(kSide, kSide, CV_8UC3);
      cv::randu(small, 0, 255);
      cv::imwrite((out / e.path().filename()).string(), small);
      retarget::WritePts((out / pts.filename()).string(), points, 0);
    }
    // For rigs that name a triangle file.
    const retarget::Points shape = retarget::ReadPts((out / "neutral_left.pts").string(), 0);
    std::string mesh;
    for (const auto& t : retarget::AutoTriangles(shape, retarget::Ibug68Outline()))
      mesh += std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
    std::FILE* f = std::fopen((out / "mesh.txt").c_str(), "w");
    if (!f || std::fputs(mesh.c_str(), f) < 0) std::abort();
    std::fclose(f);
    return out;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  RigFolder();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const fs::path& folder = RigFolder();
  fuzz::WriteInput(data, size, "rig/rig.yaml");
  return fuzz::Expect([&] {
    const Rig rig = LoadRig(folder.string());
    const RigModel model = PrepareRig(rig);
    if (model.bases.empty()) std::abort();  // a prepared rig can synthesize
  });
}
