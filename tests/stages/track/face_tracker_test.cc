// The tracker on a real annotated face moved along a known path (MovingFace), beside plain
// dlib (detector and predictor on every frame) on the same frames.
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "stages/track/face_tracker.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/moving_face.h"
#include "tests/testing/turning_head.h"

namespace retarget {

namespace {

double MeanError(const Points& got, const Points& truth) {
  double sum = 0;
  for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(got[k] - truth[k]);
  return sum / static_cast<double>(truth.size());
}

// Tracks `frames` frames of `clip` (anything with Frame(t, &truth)), the face found in every
// one, handing each frame, its true points and the track's result to `each`.
template <class Clip, class Each>
void TrackEveryFrame(FaceTracker& tracker, const Clip& clip, int frames, Each each) {
  for (int t = 0; t < frames; ++t) {
    Points truth;
    const cv::Mat frame = clip.Frame(t, &truth);
    const TrackResult r = tracker.Track(frame);
    INFO("frame " << t);
    REQUIRE(r.found);
    each(frame, truth, r);
  }
}

// The tracker's summed point error over `frames` of `clip`, and plain dlib's, on the frames
// plain dlib finds the face in (`both` of them); the tracker finds it in every frame.
struct BesidePlain {
  double ours = 0, plain = 0;
  int both = 0;
  std::string Describe() const {
    return "frames both find " + std::to_string(both) + "; error ours " +
           std::to_string(ours / both) + " px, plain " + std::to_string(plain / both) + " px";
  }
};
template <class Clip>
BesidePlain TrackBesidePlainDlib(const LandmarkDetector68& detector, const Clip& clip, int frames) {
  FaceTracker tracker(detector, {});
  BesidePlain e;
  TrackEveryFrame(tracker, clip, frames,
                  [&](const cv::Mat& frame, const Points& truth, const TrackResult& r) {
                    const auto boxes = detector.DetectFaces(frame, 640);
                    if (boxes.empty()) return;
                    e.ours += MeanError(r.points, truth);
                    e.plain += MeanError(detector.Landmarks(frame, boxes.front()), truth);
                    ++e.both;
                  });
  return e;
}

// Turned heads: the tracker's error at most this share of plain dlib's (0.95 measured at 50
// degrees; 1.09 with the predictor seeded from all the points' box, jaw and mouth included;
// 1.14 when a point the flow lost made the predictor be refused).
constexpr double kTurnedErrorRatio = 1.12;
// On its face: an error under this share of the face box's diagonal in every frame, and under
// the mean's bound over the clip (at 40 degrees the tracker's mean is 0.043, plain dlib's
// 0.041; a track sliding off reaches 0.1 within a few frames).
constexpr double kOnFaceError = 0.08, kOnFaceMeanError = 0.05;

}  // namespace

TEST_CASE("Tracking is as accurate as plain dlib and much steadier", "[track][tracker]") {
  const LandmarkDetector68 detector;
  const testing::MovingFace clip;
  FaceTracker tracker(detector, {});
  double ours = 0, plain = 0, ours_jitter = 0, plain_jitter = 0;
  Points ours_prev_err, plain_prev_err;
  const int frames = 60;
  for (int t = 0; t < frames; ++t) {
    Points truth;
    const cv::Mat frame = clip.Frame(t, &truth);
    const TrackResult r = tracker.Track(frame);
    REQUIRE(r.found);
    CHECK(r.confidence > 0.3);
    const auto boxes = detector.DetectFaces(frame, 640);
    REQUIRE_FALSE(boxes.empty());
    const Points p = detector.Landmarks(frame, boxes.front());
    ours += MeanError(r.points, truth);
    plain += MeanError(p, truth);
    Points oe, pe;
    for (size_t k = 0; k < truth.size(); ++k)
      oe.push_back(r.points[k] - truth[k]), pe.push_back(p[k] - truth[k]);
    if (t > 0) {
      ours_jitter += MeanError(oe, ours_prev_err);
      plain_jitter += MeanError(pe, plain_prev_err);
    }
    ours_prev_err = oe, plain_prev_err = pe;
  }
  INFO("error ours " << ours / frames << " px, plain " << plain / frames << " px; jitter ours "
                     << ours_jitter / frames << ", plain " << plain_jitter / frames);
  CHECK(ours <= 1.1 * plain);              // no worse than plain dlib
  CHECK(ours_jitter * 3 <= plain_jitter);  // at least three times steadier
}

TEST_CASE("A head turning to 50 degrees is held, as close as plain dlib where it finds it",
          "[track][tracker][heavy]") {
  // The flow loses points on the far side of a turned head; the predictor must still
  // correct the rest.
  const LandmarkDetector68 detector;
  const int frames = 300;
  const testing::TurningHead clip("yaw=50", frames);
  const BesidePlain e = TrackBesidePlainDlib(detector, clip, frames);
  INFO(e.Describe());
  CHECK(e.ours <= kTurnedErrorRatio * e.plain);
}

TEST_CASE("A head turning 60 degrees in half a second stays on its face",
          "[track][tracker][heavy]") {
  // 60 frames, two turns: 60 degrees away and back within 15 frames each way. The flow drifts
  // along the jaw's outline at that pace; once the predictor's seed followed it, the track
  // never came back (2.3 times plain dlib's error, where dlib finds the face).
  const LandmarkDetector68 detector;
  const int frames = 60;
  const testing::TurningHead clip("yaw=60", frames);
  const BesidePlain e = TrackBesidePlainDlib(detector, clip, frames);
  INFO(e.Describe());
  REQUIRE(e.both > frames / 3);
  CHECK(e.ours <= kTurnedErrorRatio * e.plain);  // 1.01 measured
}

TEST_CASE("A head turning to 70 degrees keeps its inner points steady", "[track][tracker][heavy]") {
  // Turned past where the predictor is reliable, flow and predictor are each off on either
  // side of the face's features: where they part, the track moves halfway toward the
  // predictor. Before, it took the predictor's point whole, and jittered 1.6 px frame to
  // frame over the inner points; 0.9 now.
  constexpr double kMaxInnerJitterPx = 1.2;
  const LandmarkDetector68 detector;
  const int frames = 300;
  const testing::TurningHead clip("yaw=70", frames);
  FaceTracker tracker(detector, {});
  testing::PointJitter jitter(17);
  TrackEveryFrame(tracker, clip, frames,
                  [&](const cv::Mat&, const Points& truth, const TrackResult& r) {
                    jitter.Add(r.points, truth);
                  });
  INFO("inner points' jitter " << jitter.Rms() << " px");
  CHECK(jitter.Rms() < kMaxInnerJitterPx);
}

TEST_CASE("A head turned 40 degrees stays tracked with another person at the frame's edge",
          "[track][tracker][heavy]") {
  const LandmarkDetector68 detector;
  const int frames = 120;
  const testing::TurningHead clip("yaw=40", frames, true);
  TrackerOptions options;
  options.face = FaceChoice::kLeftmost;  // the track starts on the turning head
  FaceTracker tracker(detector, options);
  double sum = 0;
  TrackEveryFrame(tracker, clip, frames,
                  [&](const cv::Mat&, const Points& truth, const TrackResult& r) {
                    const double error = testing::NormalisedPointError(r.points, truth);
                    CHECK(error < kOnFaceError);
                    sum += error;
                  });
  CHECK(sum / frames < kOnFaceMeanError);
}

TEST_CASE("A track put off its face is set right within two frames", "[track][tracker]") {
  // Known points a sixth to half of the face's width beside it (a track that slid): the
  // flow follows them over the skin and the background, the predictor seeded there leaves
  // them. So far apart, a detection decides at once. Before, it waited for two such
  // predictions (predicting every other frame): four frames off the face.
  const LandmarkDetector68 detector;
  const testing::MovingFace photo;
  const testing::TurningHead head("yaw=20", 300);
  for (const double shift : {0.15, 0.3, 0.5})
    for (const bool generated : {false, true}) {
      const auto frame_at = [&](int t, Points* truth) {
        return generated ? head.Frame(t, truth) : photo.Frame(t, truth);
      };
      Points truth;
      const cv::Mat first = frame_at(0, &truth);
      std::vector<cv::Point2f> extent(truth.begin(), truth.end());
      Points off = truth;
      for (auto& p : off) p.x += shift * cv::boundingRect(extent).width;
      FaceTracker tracker(detector, {});
      tracker.Start(first, off);
      TrackResult r;
      for (int t = 1; t <= 2; ++t) r = tracker.Track(frame_at(t, &truth));
      INFO((generated ? "generated head" : "real photo") << ", off by " << shift);
      if (r.found) CHECK(testing::NormalisedPointError(r.points, truth) < kOnFaceError);
    }
}

TEST_CASE("A head held turned past the detector's reach one way is found in the mirror image",
          "[track][tracker]") {
  // The generated head at 45 degrees of yaw, held: dlib's detector reaches about 55 degrees
  // turned one way and under 45 the other (tests/bench/detect_bench.cc), and finds it only
  // in the mirror image. Before, no track started on it at all.
  const LandmarkDetector68 detector;
  const int frames = 20;
  const testing::TurningHead clip("yaw=45", 20000, false, true);  // within 0.1 degrees of 45
  FaceTracker tracker(detector, {});
  int plain = 0, found = 0;
  for (int t = 0; t < frames; ++t) {
    Points truth;
    const cv::Mat frame = clip.Frame(t, &truth);
    plain += !detector.DetectFaces(frame, 640).empty();
    const TrackResult r = tracker.Track(frame);
    if (!r.found) continue;
    ++found;
    INFO("frame " << t);
    CHECK(testing::NormalisedPointError(r.points, truth) < kOnFaceError);
  }
  CHECK(plain == 0);
  CHECK(found >= frames * 3 / 4);  // 17 of 20 measured
}

TEST_CASE("A face that leaves is lost, and found again when it returns",
          "[track][tracker][row12]") {
  const LandmarkDetector68 detector;
  const testing::MovingFace clip;
  FaceTracker tracker(detector, {});
  cv::Mat empty(720, 1280, CV_8UC3);
  cv::randu(empty, 60, 120);
  int found_before = 0, found_during = 0, found_after = 0;
  for (int t = 0; t < 45; ++t) {
    const bool away = t >= 15 && t < 30;
    const cv::Mat frame = away ? empty : clip.Frame(t, nullptr);
    const TrackResult r = tracker.Track(frame);
    (t < 15 ? found_before : away ? found_during : found_after) += r.found;
  }
  CHECK(found_before == 15);
  CHECK(found_during == 0);
  CHECK(found_after == 15);
  // No face at all: never found, never a crash.
  FaceTracker blank(detector, {});
  for (int t = 0; t < 3; ++t) CHECK_FALSE(blank.Track(empty).found);
}

}  // namespace retarget

#include <opencv2/imgcodecs.hpp>

#include "media/video_reader.h"
#include "tests/testing/bench_cases.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {

TEST_CASE("The real 300-VW frame pairs are tracked close to their annotations",
          "[track][tracker]") {
  SKIP_WITHOUT_RESEARCH_FACES();
  const LandmarkDetector68 detector;
  const std::string base = testing::ResearchFacesDir() + "/300vw/";
  auto load = [&](const std::string& clip, const std::string& f, Points* truth) {
    *truth = ReadPts(base + clip + "/annot/" + f + ".pts", 1);
    return cv::imread(base + clip + "/imgs/" + f + ".jpg");
  };
  const auto error = testing::NormalisedPointError;
  // 001: detected, then tracked three frames on.
  {
    FaceTracker tracker(detector, {});
    Points truth;
    for (const char* f : {"000006", "000009"}) {
      INFO("001/" << f);
      const cv::Mat image = load("001", f, &truth);
      const TrackResult r = tracker.Track(image);
      REQUIRE(r.found);
      CHECK(error(r.points, truth) < 0.05);
    }
  }
  // 401: a bowed, turned, backlit head that dlib's frontal detector does not find (plain
  // dlib loses it as well); started from frame 731's annotation, frame 732 is followed.
  {
    FaceTracker tracker(detector, {});
    Points truth;
    const cv::Mat first = load("401", "000731", &truth);
    CHECK(detector.DetectFaces(first, 1400, LandmarkDetector68::Effort::kHarder).empty());
    tracker.Start(first, truth);
    const cv::Mat second = load("401", "000732", &truth);
    const TrackResult r = tracker.Track(second);
    REQUIRE(r.found);
    CHECK(error(r.points, truth) < 0.05);
  }
}

TEST_CASE("A real face keeps its size through a wide-open mouth", "[track][tracker]") {
  // d18: a frontal performer who opens the mouth wide (frame ~150) and closes it. Once, the
  // predictor's answer after it, fed back as the next seed, shrank the track to a point
  // within 50 frames, every shape still face-like.
  SKIP_WITHOUT_RESEARCH_VIDEOS();
  const LandmarkDetector68 detector;
  FaceTracker tracker(detector, {});
  VideoReader reader(testing::ResearchVideosDir() + "/d18.mp4", {});
  DecodedFrame frame;
  std::vector<double> widths;  // the eyes' outer corners apart: no expression moves them
  while (reader.Read(&frame)) {
    const TrackResult r = tracker.Track(frame.bgr);
    REQUIRE(r.found);
    widths.push_back(cv::norm(r.points[36] - r.points[45]));
  }
  REQUIRE(widths.size() > 200);
  std::vector<double> sorted = widths;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (size_t f = 0; f < widths.size(); ++f) {
    INFO("frame " << f);
    CHECK(widths[f] > 0.85 * median);
    CHECK(widths[f] < 1.15 * median);
  }
}

TEST_CASE("Real eye corners and nose hold still with the head through saccades",
          "[track][tracker]") {
  // d0: a performer whose eyes flick left and right (frame 28) while the head holds; the
  // flow's windows at the inner eye corners followed the irises, the corners 12-14 px off for
  // the rest of the glance and the fitted head turning with them. d12 moves the eyes and
  // head together. Every frame, each inner rigid point's move departs from their common move
  // by at most kStray of the eyes' distance (before: 0.117 on d0, 0.146 on d12; now 0.065 and
  // 0.075; a tracker's own noise is about 0.01).
  SKIP_WITHOUT_RESEARCH_VIDEOS();
  constexpr double kStray = 0.09;
  const int inner[] = {27, 28, 29, 30, 31, 35, 36, 39, 42, 45};
  const LandmarkDetector68 detector;
  for (const char* clip : {"d0", "d12"}) {
    FaceTracker tracker(detector, {});
    VideoReader reader(testing::ResearchVideosDir() + "/" + clip + ".mp4", {});
    DecodedFrame frame;
    Points previous;
    for (int f = 0; reader.Read(&frame); ++f) {
      const TrackResult r = tracker.Track(frame.bgr);
      if (!r.found) {
        previous.clear();
        continue;
      }
      if (!previous.empty()) {
        std::vector<double> dx, dy;
        for (int k : inner)
          dx.push_back(r.points[k].x - previous[k].x), dy.push_back(r.points[k].y - previous[k].y);
        const cv::Point2d common(testing::Median(dx), testing::Median(dy));
        const double eyes = cv::norm(r.points[36] - r.points[45]);
        for (int k : inner) {
          INFO(clip << " frame " << f << " point " << k);
          CHECK(cv::norm(r.points[k] - previous[k] - common) <= kStray * eyes);
        }
      }
      previous = r.points;
    }
  }
}

TEST_CASE("Real eye corners do not drift with the irises over a glance", "[track][tracker]") {
  // d0's head holds still while the eyes look left for a dozen frames (27-40) and back. The
  // flow's windows at the eye corners hold part of the eyeball, and it dragged them 2-4 px a
  // frame, under the per-frame check above, 8-12 px in all: the fitted head turned 12 degrees
  // there and back. Each corner's place across from the nose's bridge, over the eyes' width,
  // stays within kDrift of its median over the 61 frames about it (before the corners were
  // carried with the head in saccades: 0.072; now 0.046).
  SKIP_WITHOUT_RESEARCH_VIDEOS();
  constexpr double kDrift = 0.055;
  constexpr int kAbout = 30;
  const LandmarkDetector68 detector;
  FaceTracker tracker(detector, {});
  VideoReader reader(testing::ResearchVideosDir() + "/d0.mp4", {});
  DecodedFrame frame;
  std::array<std::vector<double>, 4> across;  // per corner, a frame's place
  const int corners[] = {36, 39, 42, 45};
  while (reader.Read(&frame)) {
    const TrackResult r = tracker.Track(frame.bgr);
    REQUIRE(r.found);
    const double width = r.points[45].x - r.points[36].x;
    for (int c = 0; c < 4; ++c)
      across[c].push_back((r.points[corners[c]].x - r.points[27].x) / width);
  }
  for (int c = 0; c < 4; ++c)
    for (size_t f = 0; f < across[c].size(); ++f) {
      const size_t from = f > kAbout ? f - kAbout : 0,
                   to = std::min(across[c].size(), f + kAbout + 1);
      const double median = testing::Median(
          std::vector<double>(across[c].begin() + long(from), across[c].begin() + long(to)));
      INFO("corner " << corners[c] << " frame " << f);
      CHECK(std::abs(across[c][f] - median) <= kDrift);
    }
}

TEST_CASE("With two faces the track stays on one person", "[track][tracker][row11]") {
  // Two people, the annotation on one (breakingbad.jpg: two men, the one on the right).
  const LandmarkDetector68 detector;
  for (const std::string& photo : testing::TwoFacePhotos()) {
    INFO(photo);
    testing::MovingFaceOptions o;
    o.photo = photo;
    o.size = {640, 360};
    o.face_px = 150;
    const testing::MovingFace clip(o);
    FaceTracker tracker(detector, {});
    for (int t = 0; t < 90; ++t) {
      Points truth;
      const cv::Mat frame = clip.Frame(t, &truth);
      const TrackResult r = tracker.Track(frame);
      INFO("frame " << t);
      REQUIRE(r.found);
      CHECK(MeanError(r.points, truth) < 15.0);  // px: on the annotated face, not the other
    }
  }
}

TEST_CASE("Faces at the border, tiny or filling the frame never crash the tracker",
          "[track][tracker][row14]") {
  const LandmarkDetector68 detector;
  for (const double face_px : {30.0, 700.0}) {
    testing::MovingFaceOptions o;
    o.face_px = face_px;
    const testing::MovingFace clip(o);
    FaceTracker tracker(detector, {});
    for (int t = 0; t < 5; ++t) {
      const TrackResult r = tracker.Track(clip.Frame(t, nullptr));
      if (r.found) CHECK(r.points.size() == 68);
    }
  }
  // Half out of the frame: shift a frame so the face straddles the left edge.
  const testing::MovingFace clip;
  FaceTracker tracker(detector, {});
  for (int t = 0; t < 10; ++t) {
    Points truth;
    cv::Mat frame = clip.Frame(t, &truth);
    const double shift = truth[30].x * std::min(1.0, t / 5.0);  // the nose moves to x = 0
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, -shift, 0, 1, 0);
    cv::warpAffine(frame, frame, m, frame.size());
    const TrackResult r = tracker.Track(frame);
    if (r.found) CHECK(r.points.size() == 68);
  }
  // Degenerate images.
  CHECK_FALSE(FaceTracker(detector, {}).Track(cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0))).found);
}

}  // namespace retarget
