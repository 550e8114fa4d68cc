// Tracking benchmark: a real annotated face moved along a smooth known path (MovingFace),
// tracked by FaceTracker and by plain dlib (detector and predictor on every frame), in the
// same run. Prints mean point error normalised by the face box diagonal, lost frames, jitter
// (RMS frame-to-frame change of the error: of the diagonal, in pixels, and in pixels over the
// inner points) and ms per frame.
//   track_bench [FRAMES=300] [PHOTO=image_0010.png] [KEY=VALUE of the track section...]
// PHOTO `yaw=D` or `pitch=D`: instead, the generated head (tests/testing/turning_head.h)
// turning smoothly from the front to D degrees and back, twice over the clip, drifting
// across the frame, with sensor noise (large-pose tracking); `yaw=D+other`: with another
// person at the frame's edge (the track must not slide onto them); `yaw=D+turned`: starting
// turned, at D (found only once it turns towards the camera). The tracker's results include
// the frames followed back from where a face is first found (track_backfill.h), as the
// whole-clip passes do.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/config_loader.h"
#include "stages/track/face_tracker.h"
#include "stages/track/landmark_detector.h"
#include "stages/track/track_backfill.h"
#include "stages/track/track_stage.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/moving_face.h"
#include "tests/testing/turning_head.h"

using namespace retarget;

struct Score {
  double error_sum = 0, ms = 0;
  int error_n = 0, lost = 0;
  // Jitter: of the face's diagonal over all points, and in the frame's pixels over all points
  // and over the inner ones (brows, eyes, nose, mouth: the jaw's outline slides as the head
  // turns, and the fit weighs it down).
  testing::PointJitter jitter_diag{0}, jitter_px{0}, jitter_inner_px{17};
  std::vector<double> frame_error;  // per frame, mean error/diag (NaN: lost)
  void Add(const Points& got, const Points& truth, bool found, double frame_ms) {
    ms += frame_ms;
    if (!found) {
      ++lost;
      for (auto* j : {&jitter_diag, &jitter_px, &jitter_inner_px}) j->Break();
      frame_error.push_back(NAN);
      return;
    }
    double frame_sum = 0;
    std::vector<cv::Point2f> t(truth.begin(), truth.end());
    const cv::Rect2f box = cv::boundingRect(t);
    const double diagonal = std::hypot(box.width, box.height);
    jitter_diag.Add(got, truth, 1.0 / diagonal);
    jitter_px.Add(got, truth);
    jitter_inner_px.Add(got, truth);
    for (size_t k = 0; k < truth.size(); ++k) {
      const double e = cv::norm(got[k] - truth[k]) / diagonal;
      error_sum += e;
      frame_sum += e;
      ++error_n;
    }
    frame_error.push_back(frame_sum / double(truth.size()));
  }
  double error() const { return error_n ? error_sum / error_n : NAN; }
  // The mean error over the frames where `other` found the face (and this did).
  double ErrorWhere(const Score& other) const {
    double sum = 0;
    int n = 0;
    for (size_t t = 0; t < frame_error.size() && t < other.frame_error.size(); ++t)
      if (std::isfinite(frame_error[t]) && std::isfinite(other.frame_error[t]))
        sum += frame_error[t], ++n;
    return n ? sum / n : NAN;
  }
};

namespace {
std::vector<std::string> g_args;

}  // namespace

// The test helpers check with Catch, so the work runs as one test case (catch_runner.h).
TEST_CASE("track bench") {
  const auto& a = g_args;
  const int frames = a.size() > 0 ? std::atoi(a[0].c_str()) : 300;
  testing::MovingFaceOptions options;
  if (a.size() > 1) options.photo = a[1];
  const bool generated = options.photo.find('=') != std::string::npos;
  std::unique_ptr<testing::MovingFace> photo_clip;
  std::unique_ptr<testing::TurningHead> head;
  if (generated)
    head = std::make_unique<testing::TurningHead>(
        options.photo.substr(0, options.photo.find('+')), frames,
        options.photo.find("+other") != std::string::npos,
        options.photo.find("+turned") != std::string::npos);
  else
    photo_clip = std::make_unique<testing::MovingFace>(options);
  TrackerOptions tracker_options;  // then KEY=VALUE of the track section, to compare settings
  ConfigLoader config({BindSection(tracker_options)});
  for (size_t i = 2; i < a.size(); ++i) config.ApplySet("track." + a[i]);
  config.Check();
  const LandmarkDetector68 detector;
  FaceTracker tracker(detector, tracker_options);
  TrackBackfill backfill;
  Score ours, plain;
  std::vector<Points> truths(frames);
  std::vector<TrackResult> tracked(frames);
  for (int t = 0; t < frames; ++t) {
    const cv::Mat frame = generated ? head->Frame(t, &truths[t]) : photo_clip->Frame(t, &truths[t]);
    auto start = std::chrono::steady_clock::now();
    tracked[t] = tracker.Track(frame);
    for (auto& face : backfill.Add(t, frame, tracked[t], tracker))
      tracked[face.frame] = std::move(face.track);
    ours.ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    start = std::chrono::steady_clock::now();
    const auto boxes = detector.DetectFaces(frame, 640);
    Points p;
    if (!boxes.empty()) p = detector.Landmarks(frame, boxes.front());
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    plain.Add(p, truths[t], !boxes.empty(), ms);
  }
  for (int t = 0; t < frames; ++t) ours.Add(tracked[t].points, truths[t], tracked[t].found, 0);
  if (generated)
    fmt::print("tracking {} frames of {} (1280x720, noise sigma 3)\n", frames, head->Name());
  else
    fmt::print("tracking {} frames of {} ({}x{}, face {} px, noise sigma {})\n", frames,
               options.photo, options.size.width, options.size.height, options.face_px,
               options.noise_sigma);
  if (backfill.backfilled() > 0)
    fmt::print("the tracker followed the face back into {} frames before it was found\n",
               backfill.backfilled());
  fmt::print("{:<22} {:>12} {:>6} {:>12} {:>10} {:>10} {:>10}\n", "", "error/diag", "lost",
             "jitter/diag", "jitter px", "inner px", "ms/frame");
  for (const auto& [name, s] : {std::pair<const char*, const Score&>{"retarget tracker", ours},
                                std::pair<const char*, const Score&>{"plain dlib", plain}})
    fmt::print("{:<22} {:>12.4f} {:>6} {:>12.5f} {:>10.2f} {:>10.2f} {:>10.2f}\n", name, s.error(),
               s.lost, s.jitter_diag.Rms(), s.jitter_px.Rms(), s.jitter_inner_px.Rms(),
               s.ms / frames);
  fmt::print(
      "jitter ratio plain/ours: {:.2f}  error ratio ours/plain: {:.2f}, where both find "
      "the face: {:.2f}\n",
      plain.jitter_diag.Rms() / ours.jitter_diag.Rms(), ours.error() / plain.error(),
      ours.ErrorWhere(plain) / plain.ErrorWhere(ours));
}

int main(int argc, char** argv) {
  g_args.assign(argv + 1, argv + argc);
  return testing::RunTestCases(argv[0]);
}
