// Benchmark: synthesize a face about 512x512 px from 4 source photos (texture mapping and
// blending), then composite it into a 1280x720 frame. Prints the median and quartiles of each
// over the runs. Not a test: the machines
// are shared; run it with scripts/bench-synthesize [RUNS] [THREADS].
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "face/face_layout.h"
#include "stages/composite/compositor.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/texture_mapper.h"
#include "tests/testing/synthetic_rig.h"

int main(int argc, char** argv) {
  using namespace retarget;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 200;
  if (argc > 2) cv::setNumThreads(std::atoi(argv[2]));
  const double scale = 3.6;  // the mean face spans ~512 px
  std::vector<TexturePhoto> photos;
  cv::RNG rng(1);
  for (const HeadAngles& a : {HeadAngles{-25, 0, 0}, HeadAngles{25, 0, 0}, HeadAngles{-20, 5, 0},
                              HeadAngles{20, -5, 0}}) {
    cv::Mat image(720, 720, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, 0, 255);
    photos.push_back({image, testing::ProjectFace(Ibug68MeanFace(), a, scale, {360, 360})});
  }
  const Points frontal = testing::ProjectFace(Ibug68MeanFace(), {}, scale, {360, 360});
  TextureMapper mapper(photos, AutoTriangles(frontal, Ibug68Outline()));
  const HeadAngles target_pose{10, 3, 2};
  const Points target = testing::ProjectFace(Ibug68MeanFace(), target_pose, scale, {640, 360});
  const cv::Matx33d r = RotationFromAngles(target_pose);
  std::vector<double> depth;
  for (const auto& p : Ibug68MeanFace()) depth.push_back((r * cv::Vec3d(p.x, p.y, p.z))[2]);
  const FaceRequest request{target, depth, {{0, 0.4}, {1, 0.3}, {2, 0.2}, {3, 0.1}}, {1280, 720}};
  std::vector<double> ms;
  SynthesizedFace face;
  for (int i = 0; i < runs + 10; ++i) {
    const auto start = std::chrono::steady_clock::now();
    face = mapper.Synthesize(request);
    const double t =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (i >= 10) ms.push_back(t);  // the first runs warm the caches and the thread pool
  }
  auto report = [&](std::vector<double>& t, const char* what) {
    std::sort(t.begin(), t.end());
    fmt::print("{} runs {}: median {:.2f} ms, quartiles {:.2f} .. {:.2f} ms, {} threads\n", what,
               runs, t[t.size() / 2], t[t.size() / 4], t[3 * t.size() / 4], cv::getNumThreads());
  };
  fmt::print("synthesize: face {}x{} px ({} textured), 4 sources, {} triangles drawn, {} culled\n",
             face.roi.width, face.roi.height, cv::countNonZero(face.mask), face.drawn, face.culled);
  report(ms, "synthesize");
  // Compositing that face into a 1280x720 frame with the default options (feathered edge,
  // lighting match).
  cv::Mat frame(720, 1280, CV_8UC3);
  rng.fill(frame, cv::RNG::UNIFORM, 40, 200);
  cv::GaussianBlur(frame, frame, {0, 0}, 3);
  std::vector<double> composite_ms;
  for (int i = 0; i < runs + 10; ++i) {
    cv::Mat image = frame.clone();
    const auto start = std::chrono::steady_clock::now();
    face.points = target;
    face.outline = Ibug68Outline();
    CompositeFace(image, face, target, Ibug68Layout(), CompositeOptions{});
    const double t =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (i >= 10) composite_ms.push_back(t);
  }
  report(composite_ms, "composite");
  return 0;
}
