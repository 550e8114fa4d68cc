// The expression measure: how well the output video carries the performer's expression
// while keeping the subject's face. For every clip and rig:
// - retarget runs (relative mode, defaults), then the *output video* is tracked again and
//   its features compared frame by frame with the performer's (tracked on the input): mouth
//   width, mouth opening, mouth-corner lift, eye opening and brow height, each over the
//   eyes' distance, with the head's roll taken out;
// - corr: their correlation over the clip; amp: the output's standard deviation over the
//   performer's (features the performer hardly moves are left out, "-");
// - gaze: the iris along each eye (corner to corner, face/iris.h), the output's against the
//   performer's, where both are seen surely (eyes that hardly look about: "-");
// - id: identity, the output's inner face (brows, eyes, nose, mouth) affine-aligned to the
//   performer's same frame, over the same aligned to the subject's neutral (its rig's neutral
//   photos tracked the same way), all with the pose taken out, medians over the quarter of
//   frames where the performer's mouth is least open and wide (at rest, the output should be
//   the subject's own face): how many times closer to the subject it is. Passthrough scores
//   0, a frozen subject scores high but no correlation.
// Clips: the real performers of ../shared/data/video (when present) and generated performers
// that start smiling, talk and blink. Rigs: a generated subject (neutral + smile, and with
// open), and a real photo (../shared/data/faces/image_0010.png) warped to those expressions,
// with its mirror image as a second pose.
//   expression_bench [WORD...]   only the cases whose "clip rig" name contains every WORD
//   RETARGET_BENCH_ARGS="--set fit.motion_gain=0"   more arguments for every retarget run
// Targets: corr >= 0.85 and amp 0.6-1.5 for every feature the performer moves (gaze: amp
// 0.7-1.3), id >= 2.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>

#include "stages/fit/expression_transfer.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/pts_io.h"
#include "stages/rig/rig.h"
#include "stages/track/track_io.h"
#include "tests/testing/bench_cases.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/expression_photo.h"
#include "tests/testing/ground_truth.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget::testing {
namespace {

std::vector<std::string> g_words;
namespace fs = std::filesystem;

// The points with the head's pose and the face's size taken out: put in the head frame of
// the mean 3-D face (fitted on its rigid points), eyes' midpoint at the origin, the eye line
// along x, the eyes one unit apart. Pose would otherwise move every feature (a nod shortens
// the brows' height), in the performer and the output alike.
Points Normalised(const Points& p) {
  const CanonicalShape c =
      Canonicalize(p, Ibug68MeanFace(), DefaultRigidPoints(PointScheme::kIbug68, 68));
  const Points& q = c.ok ? c.shape : p;
  static const FaceLayout layout = Ibug68Layout();
  const cv::Point2d left = Centroid(q, layout.eyes[0]), right = Centroid(q, layout.eyes[1]);
  const cv::Point2d axis = right - left, mid = 0.5 * (left + right);
  const double iod = cv::norm(axis), cs = axis.x / iod, sn = axis.y / iod;
  Points out;
  for (const auto& v : q) {
    const cv::Point2d d = v - mid;
    out.emplace_back((cs * d.x + sn * d.y) / iod, (-sn * d.x + cs * d.y) / iod);
  }
  return out;
}

double Mean(const Points& p, std::initializer_list<int> idx, bool y) {
  double sum = 0;
  for (int k : idx) sum += y ? p[k].y : p[k].x;
  return sum / double(idx.size());
}

struct Feature {
  const char* name;
  double (*of)(const Points&);
};
const Feature kFeatures[] = {
    {"width", [](const Points& n) { return cv::norm(n[54] - n[48]); }},
    {"open", [](const Points& n) { return n[66].y - n[62].y; }},
    {"lift",
     [](const Points& n) {
       return Mean(n, {62, 66}, true) - Mean(n, {48, 54}, true);
     }},
    {"eye",
     [](const Points& n) {
       return (n[41].y - n[37].y + n[40].y - n[38].y + n[47].y - n[43].y + n[46].y - n[44].y) / 4;
     }},
    {"brow",
     [](const Points& n) {
       return Mean(n, {36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47}, true) -
              Mean(n, {17, 18, 19, 20, 21, 22, 23, 24, 25, 26}, true);
     }},
};
constexpr double kMoves = 0.01;      // a performer's feature std below this: not moved
constexpr double kGazeMoves = 0.03;  // of the eye's width: eyes that look about

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = double(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i)
    sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma),
        sbb += (b[i] - mb) * (b[i] - mb);
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0;
}

// RMS of the inner face's points (17..67) after the best affine map of `a` onto `b`, over the
// eyes' distance of `b`.
double InnerDistance(const Points& a, const Points& b) {
  std::vector<cv::Point2f> from, to;
  for (int k = 17; k < 68; ++k) from.emplace_back(a[k]), to.emplace_back(b[k]);
  cv::Mat m = cv::Mat::zeros(2, 3, CV_64F);
  {  // least squares: [x y 1] M' = [x' y']
    cv::Mat A(int(from.size()), 3, CV_64F), B(int(from.size()), 2, CV_64F);
    for (int i = 0; i < A.rows; ++i) {
      A.at<double>(i, 0) = from[i].x, A.at<double>(i, 1) = from[i].y, A.at<double>(i, 2) = 1;
      B.at<double>(i, 0) = to[i].x, B.at<double>(i, 1) = to[i].y;
    }
    cv::Mat x;
    cv::solve(A, B, x, cv::DECOMP_SVD);
    m = x.t();
  }
  double sum = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const cv::Point2d p(
        m.at<double>(0, 0) * from[i].x + m.at<double>(0, 1) * from[i].y + m.at<double>(0, 2),
        m.at<double>(1, 0) * from[i].x + m.at<double>(1, 1) * from[i].y + m.at<double>(1, 2));
    sum += (p - cv::Point2d(to[i])).dot(p - cv::Point2d(to[i]));
  }
  return std::sqrt(sum / double(from.size())) / EyeDistance68(b);
}

// A rig, and its subject's neutral face as the tracker sees it, pose taken out: the neutral
// photos tracked like the videos (the tracker's own bias on a face cancels), normalised,
// averaged.
struct RigCase {
  std::string name, folder;
  Points neutral;
};

Points TrackedNeutral(const std::string& folder, const TempDir& dir) {
  Points sum;
  int n = 0;
  for (const auto& e : fs::directory_iterator(folder)) {
    const std::string file = e.path().filename().string();
    if (file.rfind("neutral", 0) != 0 || e.path().extension() != ".png") continue;
    // A one-frame video of the photo, tracked as the clips are.
    const std::string clip = dir / (fs::path(folder).filename().string() + "." + file + ".mkv");
    Ffmpeg({"-i", e.path().string(), "-c:v", "ffv1", clip});
    const std::string out = clip + ".track.jsonl";
    const CommandResult r = RunRetarget({"-q", "track", "-i", clip, "-o", out, "--overwrite"});
    REQUIRE(r.exit_code == 0);
    auto reader = OpenTrack(out, 0);
    const auto face = reader->Next();
    if (!face) continue;
    const Points p = Normalised(face->points);
    if (sum.empty()) sum.assign(p.size(), cv::Point2d(0, 0));
    for (size_t k = 0; k < p.size(); ++k) sum[k] += p[k];
    ++n;
  }
  REQUIRE(n > 0);
  for (auto& p : sum) p *= 1.0 / n;
  return sum;
}

void Measure(const BenchClip& clip, const Track& performer, const RigCase& rig, const TempDir& dir,
             Verdict* verdict) {
  const std::string out = dir / (clip.name + "." + rig.name + ".mkv");
  RetargetLossless(clip.video, rig.folder, out);
  const Track output = TrackVideo(out, dir, clip.name + "." + rig.name);
  const auto performer_gaze = TrackedGaze(dir, clip.name),
             output_gaze = TrackedGaze(dir, clip.name + "." + rig.name);
  std::vector<double> gaze_in, gaze_out;
  for (const auto& [frame, g] : performer_gaze)
    if (const auto it = output_gaze.find(frame); it != output_gaze.end())
      gaze_in.push_back(g), gaze_out.push_back(it->second);
  std::vector<std::vector<double>> perf(std::size(kFeatures)), outv(std::size(kFeatures));
  std::vector<double> to_performer, to_subject;
  std::vector<Points> performer_shapes;
  for (const auto& [frame, p] : performer) {
    const auto it = output.find(frame);
    if (it == output.end()) continue;
    const Points np = Normalised(p), no = Normalised(it->second);
    for (size_t f = 0; f < std::size(kFeatures); ++f)
      perf[f].push_back(kFeatures[f].of(np)), outv[f].push_back(kFeatures[f].of(no));
    to_performer.push_back(InnerDistance(no, np));
    to_subject.push_back(InnerDistance(no, rig.neutral));
    performer_shapes.push_back(np);
  }
  // Identity where the performer rests: the quarter of frames with their mouth least open and
  // least wide (there the output should be the subject's neutral, not the performer's), and,
  // now that the upper face follows, of those the half whose lids and brows are nearest their
  // usual place (a performer who frowns or shuts the eyes with a calm mouth is not at rest,
  // and the output rightly frowns or shuts them too). `id` is the whole face's; `id mouth`,
  // the mouth's alone, as the measure was before.
  std::vector<std::pair<double, size_t>> calm;
  for (size_t i = 0; i < performer_shapes.size(); ++i)
    calm.emplace_back(kFeatures[1].of(performer_shapes[i]) + kFeatures[0].of(performer_shapes[i]),
                      i);
  std::sort(calm.begin(), calm.end());
  calm.resize(std::max<size_t>(1, calm.size() / 4));
  std::vector<double> eyes_all, brows_all;
  for (const auto& shape : performer_shapes)
    eyes_all.push_back(kFeatures[3].of(shape)), brows_all.push_back(kFeatures[4].of(shape));
  // The lids rest open, at an upper quantile of the clip's openings, as the fit takes their
  // rest (stages/fit/expression_transfer.cc): a performer who squints through half the clip
  // has a squint for the median.
  std::vector<double> eyes_sorted = eyes_all;
  std::sort(eyes_sorted.begin(), eyes_sorted.end());
  const double eye_usual = eyes_sorted[size_t(0.7 * double(eyes_sorted.size() - 1))],
               brow_usual = Median(brows_all);
  const double eye_spread = std::max(Std(eyes_all), 1e-6),
               brow_spread = std::max(Std(brows_all), 1e-6);
  std::vector<std::pair<double, size_t>> still;
  for (const auto& [d, i] : calm)
    still.emplace_back(
        std::abs(kFeatures[3].of(performer_shapes[i]) - eye_usual) / eye_spread +
            std::abs(kFeatures[4].of(performer_shapes[i]) - brow_usual) / brow_spread,
        i);
  std::sort(still.begin(), still.end());
  still.resize(std::max<size_t>(1, still.size() / 2));
  std::vector<double> rest_performer, rest_subject, mouth_performer, mouth_subject;
  for (const auto& [d, i] : still)
    rest_performer.push_back(to_performer[i]), rest_subject.push_back(to_subject[i]);
  for (const auto& [d, i] : calm)
    mouth_performer.push_back(to_performer[i]), mouth_subject.push_back(to_subject[i]);
  std::string row = fmt::format("{:<18} {:<10} {:>5}", clip.name, rig.name, perf[0].size());
  bool pass = perf[0].size() > 10;
  for (size_t f = 0; f < std::size(kFeatures); ++f) {
    if (perf[f].size() < 10 || Std(perf[f]) < kMoves) {
      row += fmt::format(" {:>11}", "-");
      continue;
    }
    const double c = Correlation(perf[f], outv[f]), a = Std(outv[f]) / Std(perf[f]);
    pass &= c >= 0.85 && a >= 0.6 && a <= 1.5;
    row += fmt::format(" {:>5.2f}/{:<5.2f}", c, a);
  }
  if (gaze_in.size() < 10 || Std(gaze_in) < kGazeMoves) {
    row += fmt::format(" {:>11}", "-");
  } else {
    const double c = Correlation(gaze_in, gaze_out), a = Std(gaze_out) / Std(gaze_in);
    pass &= c >= 0.85 && a >= 0.7 && a <= 1.3;
    row += fmt::format(" {:>5.2f}/{:<5.2f}", c, a);
  }
  const double id = Median(rest_performer) / Median(rest_subject);
  const double id_mouth = Median(mouth_performer) / Median(mouth_subject);
  pass &= id >= 2;
  row += fmt::format(" {:>6.2f} {:>8.2f}  {}", id, id_mouth, pass ? "ok" : "MISSED");
  fmt::print("{}\n", row);
  std::fflush(stdout);
  ++verdict->cases;
  verdict->passed += pass;
}

TEST_CASE("expression bench") {
  TempDir dir;
  const std::vector<std::string> rig_names{"gen-ns", "gen-nso", "photo-ns", "photo-nso", "photo-1"};
  const std::vector<BenchClip> clips = ClipsFor(dir, rig_names, g_words);
  std::vector<RigCase> rigs;
  for (const auto& name : rig_names)
    if (BenchRigAvailable(name)) {
      const std::string folder = BenchRig(dir, name);
      rigs.push_back({name, folder, TrackedNeutral(folder, dir)});
    }
  fmt::print(
      "corr/amp per feature (output video tracked again, against the performer); id: "
      "times closer to the subject than to the performer\n");
  fmt::print("{:<18} {:<10} {:>5} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>6} {:>8}\n", "clip",
             "rig", "frames", "width", "open", "lift", "eye", "brow", "gaze", "id", "id mouth");
  Verdict verdict;
  for (const auto& clip : clips) {
    const Track performer = TrackVideo(clip.video, dir, clip.name);
    for (const auto& rig : rigs)
      if (Matches(clip.name + " " + rig.name, g_words))
        Measure(clip, performer, rig, dir, &verdict);
  }
  fmt::print("{} of {} cases meet every target\n", verdict.passed, verdict.cases);
}

}  // namespace
}  // namespace retarget::testing

int main(int argc, char** argv) {
  retarget::testing::g_words.assign(argv + 1, argv + argc);
  return retarget::testing::RunTestCases(argv[0]);
}
