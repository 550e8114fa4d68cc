// Detection benchmark: where a track can start. Heads held turned (the generated head at
// yaw 0 to +-75 and pitch +-35, 1280x720 with sensor noise) and the real annotated photos
// and video frames with their mirrors: for each, how often dlib's frontal detector finds the
// face, on the image and on its mirror; how often OpenCV's profile cascades (Haar and LBP,
// from opencv-data) do, on the image and its mirror, with their boxes elsewhere ("false");
// how often a fresh tracker starts on the face in its first frame, its point error there
// ("off": started, but more than 0.1 of the face's diagonal away), and the cost of each.
//   detect_bench [FRAMES=6]
// With DETECT_BENCH_DUMP=DIR: each generated case's first frame, and each "off" start drawn
// (truth green, track red), as PNG files in DIR, to look at.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "face/face_layout.h"
#include "stages/track/face_tracker.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/image_measures.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/test_photos.h"
#include "tests/testing/turning_head.h"

using namespace retarget;

namespace {

std::vector<std::string> g_args;

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

cv::Rect TruthBox(const Points& truth) {
  std::vector<cv::Point2f> p(truth.begin(), truth.end());
  return cv::boundingRect(p);
}

bool Covers(const cv::Rect& box, const Points& truth) {
  const cv::Rect t = TruthBox(truth);
  const cv::Point centre(t.x + t.width / 2, t.y + t.height / 2);
  return box.contains(centre) && box.width > t.width / 3 && box.width < 3 * t.width;
}

// A profile cascade on the image scaled to 640 px and on its mirror (it looks one way), as
// OpenCV's defaults run it: boxes in the image's pixels.
struct ProfileCascade {
  explicit ProfileCascade(const std::string& path) { REQUIRE(cascade.load(path)); }
  std::vector<cv::Rect> Detect(const cv::Mat& gray) {
    const double scale = std::min(1.0, 640.0 / std::max(gray.cols, gray.rows));
    cv::Mat scaled, mirrored;
    cv::resize(gray, scaled, {}, scale, scale, cv::INTER_AREA);
    cv::equalizeHist(scaled, scaled);
    cv::flip(scaled, mirrored, 1);
    std::vector<cv::Rect> found, in_mirror, boxes;
    cascade.detectMultiScale(scaled, found, 1.1, 3, 0, {24, 24});
    cascade.detectMultiScale(mirrored, in_mirror, 1.1, 3, 0, {24, 24});
    for (cv::Rect r : in_mirror)
      found.push_back({scaled.cols - r.x - r.width, r.y, r.width, r.height});
    for (const cv::Rect& r : found)
      boxes.push_back({cvRound(r.x / scale), cvRound(r.y / scale), cvRound(r.width / scale),
                       cvRound(r.height / scale)});
    return boxes;
  }
  cv::CascadeClassifier cascade;
};

struct Row {
  int n = 0, dlib = 0, dlib_mirror = 0, started = 0, started_off = 0;
  int profile[2] = {0, 0}, profile_false[2] = {0, 0};  // Haar, LBP
  double dlib_ms = 0, profile_ms[2] = {0, 0}, start_ms = 0, error = 0;
};

void Measure(const LandmarkDetector68& landmarks, std::vector<ProfileCascade>& cascades,
             const cv::Mat& frame, const Points& truth, Row* row) {
  ++row->n;
  auto t0 = std::chrono::steady_clock::now();
  const auto boxes = landmarks.DetectFaces(frame, 640);
  row->dlib_ms += Ms(t0);
  for (const auto& b : boxes)
    if (Covers(b, truth)) {
      ++row->dlib;
      break;
    }
  {
    cv::Mat mirrored;
    cv::flip(frame, mirrored, 1);
    for (cv::Rect b : landmarks.DetectFaces(mirrored, 640)) {
      b.x = frame.cols - b.x - b.width;
      if (Covers(b, truth)) {
        ++row->dlib_mirror;
        break;
      }
    }
  }
  const cv::Mat gray = GrayImage(frame);
  for (size_t c = 0; c < cascades.size(); ++c) {
    t0 = std::chrono::steady_clock::now();
    const auto found = cascades[c].Detect(gray);
    row->profile_ms[c] += Ms(t0);
    bool hit = false;
    for (const auto& b : found) {
      if (Covers(b, truth))
        hit = true;
      else
        ++row->profile_false[c];
    }
    row->profile[c] += hit;
  }
  FaceTracker tracker(landmarks, {});
  t0 = std::chrono::steady_clock::now();
  const TrackResult r = tracker.Track(frame);
  row->start_ms += Ms(t0);
  if (!r.found) return;
  const double e = testing::NormalisedPointError(r.points, truth);
  if (const char* dump = std::getenv("DETECT_BENCH_DUMP"); dump && e > 0.1) {
    cv::Mat shown = frame.clone();
    for (const auto& p : truth) cv::circle(shown, p, 2, {0, 255, 0}, -1);
    for (const auto& p : r.points) cv::circle(shown, p, 2, {0, 0, 255}, -1);
    static int dumped = 0;
    cv::imwrite(fmt::format("{}/off{}.png", dump, ++dumped), shown);
    fmt::print("off by {:.3f}\n", e);
  }
  if (e > 0.1) {
    ++row->started_off;  // a track started, but not on this face
    return;
  }
  ++row->started;
  row->error += e;
}

void Print(const std::string& name, const Row& r) {
  const auto pc = [&](int k) { return 100.0 * k / r.n; };
  fmt::print(
      "{:<20} {:>3} {:>5.0f}% {:>6.0f}% {:>5.0f}% {:>4} {:>5.0f}% {:>4} {:>7.0f}% {:>4} {:>8.4f} "
      "{:>6.1f} {:>6.1f} {:>6.1f} {:>6.1f}\n",
      name, r.n, pc(r.dlib), pc(r.dlib_mirror), pc(r.profile[0]), r.profile_false[0],
      pc(r.profile[1]), r.profile_false[1], pc(r.started), r.started_off,
      r.started ? r.error / r.started : NAN, r.dlib_ms / r.n, r.profile_ms[0] / r.n,
      r.profile_ms[1] / r.n, r.start_ms / r.n);
}

}  // namespace

TEST_CASE("detect bench") {
  const int frames_per_case = g_args.size() > 0 ? std::atoi(g_args[0].c_str()) : 6;
  const LandmarkDetector68 landmarks;
  std::vector<ProfileCascade> cascades;
  cascades.emplace_back("/usr/share/opencv4/haarcascades/haarcascade_profileface.xml");
  cascades.emplace_back("/usr/share/opencv4/lbpcascades/lbpcascade_profileface.xml");
  fmt::print(
      "{:<20} {:>3} {:>6} {:>7} {:>6} {:>4} {:>6} {:>4} {:>8} {:>4} {:>8} {:>6} {:>6} "
      "{:>6} {:>6}\n",
      "case", "n", "dlib", "mirror", "haar", "else", "lbp", "else", "started", "off", "err/diag",
      "dlib", "haar", "lbp", "start");
  fmt::print("{:>118}\n", "(ms per frame)");
  // The generated head held turned: frames near the start of a long "starting turned" clip
  // are at the full angle, at places along its drift.
  const std::vector<std::string> specs{"yaw=0",   "yaw=30",   "yaw=-30",  "yaw=45",  "yaw=-45",
                                       "yaw=55",  "yaw=-55",  "yaw=65",   "yaw=-65", "yaw=75",
                                       "yaw=-75", "pitch=35", "pitch=-35"};
  for (const auto& spec : specs) {
    const int frames = 20000;
    const testing::TurningHead head(spec, frames, false, true);
    Row row;
    for (int i = 0; i < frames_per_case; ++i) {
      Points truth;
      const cv::Mat frame = head.Frame(i * 47 % 60, &truth);  // within 0.1 degrees of the angle
      if (const char* dump = std::getenv("DETECT_BENCH_DUMP"); dump && i == 0)
        cv::imwrite(std::string(dump) + "/" + spec + ".png", frame);
      Measure(landmarks, cascades, frame, truth, &row);
    }
    Print("generated " + spec, row);
  }
  // The real photos and their mirrors, at two sizes in a 1280x720 frame.
  for (const auto& name : testing::RealPhotos()) {
    const testing::TestPhoto photo = testing::LoadTestPhoto(name);
    Row row;
    for (const bool mirror : {false, true})
      for (const double face_px : {160.0, 300.0}) {
        cv::Mat image = photo.image;
        Points points = photo.points;
        if (mirror) {
          cv::flip(photo.image, image, 1);
          points = MirrorIbug68(photo.points, photo.image.cols);
        }
        const cv::Rect t = TruthBox(points);
        const double s = face_px / t.width;
        cv::Mat frame(720, 1280, CV_8UC3, cv::Scalar(110, 120, 130));
        const cv::Point2d shift =
            cv::Point2d(640, 360) - s * cv::Point2d(t.x + t.width / 2.0, t.y + t.height / 2.0);
        const cv::Matx23d m(s, 0, shift.x, 0, s, shift.y);
        cv::warpAffine(image, frame, m, frame.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
        Points truth;
        for (const auto& p : points) truth.push_back({s * p.x + shift.x, s * p.y + shift.y});
        Measure(landmarks, cascades, frame, truth, &row);
      }
    Print(name, row);
  }
  // The real video frames of 300-VW as they are, and mirrored (401: a bowed, turned, backlit
  // head).
  if (testing::HaveResearchFaces())
    for (const auto& [clip, frames] :
         {std::pair<std::string, std::vector<std::string>>{"001", {"000006", "000009"}},
          {"401", {"000731", "000732"}}}) {
      Row row;
      for (const auto& f : frames)
        for (const bool mirror : {false, true}) {
          const std::string base = testing::ResearchFacesDir() + "/300vw/" + clip;
          cv::Mat frame = cv::imread(base + "/imgs/" + f + ".jpg");
          Points truth = ReadPts(base + "/annot/" + f + ".pts", 1);
          if (mirror) {
            cv::flip(frame, frame, 1);
            truth = MirrorIbug68(truth, frame.cols);
          }
          Measure(landmarks, cascades, frame, truth, &row);
        }
      Print("300-VW " + clip, row);
    }
}

int main(int argc, char** argv) {
  g_args.assign(argv + 1, argv + argc);
  return testing::RunTestCases(argv[0]);
}
