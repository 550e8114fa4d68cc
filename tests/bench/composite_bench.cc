// The compositing measure: does the face belong to the head it is put on? For every clip and
// rig, retarget runs losslessly (FFV1), and every 5th frame of the output is compared with
// the input around the performer's own points (tracked on the input):
// - spill: the share of the face's surroundings (outside the hull of the performer's points
//   grown by 0.15 eye distances, within 0.6 of them) that the output changed perceptibly
//   (by more than 12 of 255 in some channel);
// - dE: CIE76 colour difference between input and output on the two cheeks (mean Lab of a
//   patch of 0.12 eye distances);
// - seam: the mean gradient along the edge of the changed region (a band of 0.08 eye
//   distances each way), output over input: 1 when the edge adds nothing;
// - hf: high-frequency energy (what a blur of 1 px takes) on the cheeks, output over input;
// - pops: frames where the output's face changes from the frame before by at least 3 times
//   its clip's median change while the input's face changes by less than half that factor
//   (over its own median) within 2 frames (mean |difference| inside the hull of the
//   performer's points, every frame): the drawn face switching where the performer did not
//   move.
//   composite_bench [WORD...]   only the cases whose "clip rig" name contains every WORD
//   RETARGET_BENCH_ARGS="--set composite.mode=poisson"   more arguments for every run
// Targets: spill <= 1%, dE <= 3, seam <= 1.1, hf 0.8-1.25, no pops, on every clip and rig.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>

#include "tests/testing/bench_cases.h"
#include "tests/testing/catch_runner.h"
#include "tests/testing/helpers.h"

namespace retarget::testing {
namespace {

std::vector<std::string> g_words;
constexpr int kEvery = 5;
constexpr int kChanged = 12;

std::array<cv::Point2d, 2> Cheeks(const Points& p) {
  return {0.4 * p[2] + 0.4 * p[31] + 0.2 * p[40], 0.4 * p[14] + 0.4 * p[35] + 0.2 * p[47]};
}

cv::Mat HullMask(const Points& p, cv::Size size, double grow) {
  std::vector<cv::Point2f> all(p.begin(), p.end()), hull;
  cv::convexHull(all, hull);
  std::vector<cv::Point> poly;
  for (const auto& h : hull) poly.emplace_back(h);
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255);
  const int r = std::max(1, int(std::lround(grow)));
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  return mask;
}

cv::Vec3d MeanLab(const cv::Mat& bgr, cv::Point2d at, int r) {
  const cv::Rect box = cv::Rect(cvRound(at.x) - r, cvRound(at.y) - r, 2 * r + 1, 2 * r + 1) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat f, lab;
  bgr(box).convertTo(f, CV_32FC3, 1.0 / 255);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  const cv::Scalar m = cv::mean(lab);
  return {m[0], m[1], m[2]};
}

double HighFrequency(const cv::Mat& bgr, cv::Point2d at, int r) {
  const cv::Rect box = cv::Rect(cvRound(at.x) - r, cvRound(at.y) - r, 2 * r + 1, 2 * r + 1) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat grey, blurred;
  cv::cvtColor(bgr(box), grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, blurred, {0, 0}, 1.0);
  cv::Scalar m, s;
  cv::meanStdDev(grey - blurred, m, s);
  return s[0];
}

cv::Mat Gradient(const cv::Mat& bgr) {
  cv::Mat grey, gx, gy, mag;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Sobel(grey, gx, CV_32F, 1, 0);
  cv::Sobel(grey, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, mag);
  return mag;
}

constexpr double kSpike = 3;  // times the clip's median frame-to-frame change
constexpr int kNear = 2;      // an input spike this many frames away explains an output one

// Each frame's mean |change| from the frame before inside the face (NaN without a face).
std::vector<double> FaceChange(const std::vector<cv::Mat>& video, const Track& performer) {
  std::vector<double> change(video.size(), NAN);
  for (size_t f = 1; f < video.size(); ++f) {
    const auto it = performer.find(int64_t(f));
    if (it == performer.end() || !performer.count(int64_t(f) - 1)) continue;
    cv::Mat diff;
    cv::absdiff(video[f], video[f - 1], diff);
    change[f] = cv::mean(diff, HullMask(it->second, diff.size(), 0))[0];
  }
  return change;
}

// The frames whose output change spikes with no input spike near it: each change over its own
// clip's median (the drawn face is smoother than the video, so its median is lower), and an
// input change within kNear frames at least half the output's factor explains it.
std::vector<size_t> UnexplainedPops(const std::vector<double>& out, const std::vector<double>& in) {
  const auto relative = [](const std::vector<double>& c) {
    std::vector<double> known;
    for (double v : c)
      if (std::isfinite(v)) known.push_back(v);
    const double median = std::max(Median(known), 1e-6);
    std::vector<double> r(c.size(), 0.0);
    for (size_t f = 0; f < c.size(); ++f) r[f] = std::isfinite(c[f]) ? c[f] / median : 0.0;
    return r;
  };
  const std::vector<double> o = relative(out), i = relative(in);
  std::vector<size_t> pops;
  for (size_t f = 0; f < o.size(); ++f) {
    if (o[f] < kSpike) continue;
    double near = 0;
    for (size_t g = f >= kNear ? f - kNear : 0; g <= f + kNear && g < i.size(); ++g)
      near = std::max(near, i[g]);
    if (near < 0.5 * o[f]) pops.push_back(f);
  }
  return pops;
}

void Measure(const BenchClip& clip, const Track& performer, const std::string& rig_name,
             const std::string& rig, const TempDir& dir, Verdict* verdict) {
  const std::string out = dir / (clip.name + "." + rig_name + ".mkv");
  RetargetLossless(clip.video, rig, out);
  const auto input = DecodeWithFfmpeg(clip.video), output = DecodeWithFfmpeg(out);
  REQUIRE(input.size() == output.size());
  std::vector<double> spill, de, seam, hf;
  for (size_t f = 0; f < input.size(); f += kEvery) {
    const auto it = performer.find(int64_t(f));
    if (it == performer.end()) continue;
    const Points& p = it->second;
    const double iod = EyeDistance68(p);
    const cv::Mat& in = input[f];
    const cv::Mat& o = output[f];
    cv::Mat diff, changed;
    cv::absdiff(in, o, diff);
    cv::Mat channels[3];
    cv::split(diff, channels);
    changed = cv::max(cv::max(channels[0], channels[1]), channels[2]) > kChanged;
    const cv::Mat face = HullMask(p, in.size(), 0.15 * iod);
    const cv::Mat around = HullMask(p, in.size(), 0.6 * iod) & ~face;
    const int total = cv::countNonZero(around);
    if (total > 0) spill.push_back(double(cv::countNonZero(changed & around)) / total);
    const int r = std::max(2, int(0.12 * iod));
    for (const auto& c : Cheeks(p)) {
      de.push_back(cv::norm(MeanLab(in, c, r) - MeanLab(o, c, r)));
      const double base = HighFrequency(in, c, r);
      if (base > 0.3) hf.push_back(HighFrequency(o, c, r) / base);
    }
    // The changed region's edge, a band each way.
    cv::Mat region;
    cv::morphologyEx(changed, region, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    if (cv::countNonZero(region) < 50) continue;
    const int band = std::max(2, int(0.08 * iod));
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * band + 1, 2 * band + 1});
    cv::Mat grown, shrunk;
    cv::dilate(region, grown, kernel);
    cv::erode(region, shrunk, kernel);
    const cv::Mat edge = grown & ~shrunk;
    const double before = cv::mean(Gradient(in), edge)[0], after = cv::mean(Gradient(o), edge)[0];
    if (before > 0) seam.push_back(after / before);
  }
  const std::vector<size_t> pops =
      UnexplainedPops(FaceChange(output, performer), FaceChange(input, performer));
  std::string at;
  for (size_t k = 0; k < pops.size() && k < 6; ++k) at += fmt::format(" {}", pops[k]);
  const double s = Mean(spill), d = Mean(de), sr = Mean(seam), h = Mean(hf);
  const bool pass = s <= 0.01 && d <= 3 && sr <= 1.1 && h >= 0.8 && h <= 1.25 && pops.empty();
  fmt::print("{:<18} {:<10} {:>7.2f}% {:>6.2f} {:>6.2f} {:>6.2f} {:>5}  {}{}\n", clip.name,
             rig_name, 100 * s, d, sr, h, pops.size(), pass ? "ok" : "MISSED",
             pops.empty() ? "" : "  (pops at" + at + (pops.size() > 6 ? " ..." : "") + ")");
  std::fflush(stdout);
  ++verdict->cases;
  verdict->passed += pass;
}

TEST_CASE("composite bench") {
  TempDir dir;
  const std::vector<std::string> rigs{"photo-ns", "glasses-n", "gen-nso"};
  const std::vector<BenchClip> clips = ClipsFor(dir, rigs, g_words);
  fmt::print("{:<18} {:<10} {:>8} {:>6} {:>6} {:>6} {:>5}\n", "clip", "rig", "spill", "dE", "seam",
             "hf", "pops");
  Verdict verdict;
  for (const auto& clip : clips) {
    const Track performer = TrackVideo(clip.video, dir, clip.name);
    for (const auto& rig : rigs)
      if (Matches(clip.name + " " + rig, g_words) && BenchRigAvailable(rig))
        Measure(clip, performer, rig, BenchRig(dir, rig), dir, &verdict);
  }
  fmt::print("{} of {} cases meet every target\n", verdict.passed, verdict.cases);
}

}  // namespace
}  // namespace retarget::testing

int main(int argc, char** argv) {
  retarget::testing::g_words.assign(argv + 1, argv + argc);
  return retarget::testing::RunTestCases(argv[0]);
}
