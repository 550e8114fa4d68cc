#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "face/face_layout.h"
#include "stages/composite/compositor.h"
#include "stages/composite/glasses.h"
#include "stages/rig/mean_face.h"
#include "stages/rig/triangulation.h"
#include "stages/synthesize/texture_mapper.h"
#include "tests/testing/synthetic_rig.h"

namespace retarget {
using namespace testing;

namespace {

// A synthesized face: a mesh of `points` inside `outline` textured with `texture`
// (canvas-sized, the face drawn where its points are); `alpha`: its opacity per point (empty:
// opaque).
SynthesizedFace TexturedFace(const Points& points, const cv::Mat& texture,
                             const std::vector<int>& outline = Ibug68Outline(),
                             std::vector<float> alpha = {}) {
  TextureMapper mapper({{texture, points}}, AutoTriangles(points, outline));
  FaceRequest request{points, {}, {{0, 1.0}}, texture.size()};
  request.point_alpha = std::move(alpha);
  SynthesizedFace face = mapper.Synthesize(request);
  face.points = points;
  face.outline = outline;
  return face;
}
SynthesizedFace FlatFace(const Points& points, cv::Size canvas, cv::Scalar colour) {
  return TexturedFace(points, cv::Mat(canvas, CV_8UC3, colour));
}

cv::Vec3d LabAt(const cv::Mat& bgr, cv::Point at, int r = 3) {
  cv::Mat f, lab;
  bgr(cv::Rect(at.x - r, at.y - r, 2 * r + 1, 2 * r + 1)).convertTo(f, CV_32FC3, 1.0 / 255);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  const cv::Scalar m = cv::mean(lab);
  return {m[0], m[1], m[2]};
}

// A flat face of `colour` with a forehead band the way the synthesizer draws one: each brow
// point moved up by half the eyes' distance, the face's opacity fading from 1 at the brows to
// 0 at the band's top, the outline the jaw and then the band's top back.
SynthesizedFace FlatFaceWithForehead(const Points& points, cv::Size canvas, cv::Scalar colour) {
  const FaceLayout layout = Ibug68Layout();
  Points all = points;
  const double unit = EyeDistance(points, layout);
  for (int b : layout.brows) all.push_back(points[b] + cv::Point2d(0, -0.5 * unit));
  std::vector<int> outline = layout.jaw;
  for (int i = int(layout.brows.size()) - 1; i >= 0; --i) outline.push_back(68 + i);
  std::vector<float> alpha(all.size(), 1.f);
  std::fill(alpha.begin() + 68, alpha.end(), 0.f);
  return TexturedFace(all, cv::Mat(canvas, CV_8UC3, colour), outline, std::move(alpha));
}

// Each brow of `p` moved up by `lift`, drawn into `image` as a line of `thickness`.
void DrawRaisedBrows(cv::Mat& image, const Points& p, double lift, cv::Scalar colour,
                     int thickness) {
  const FaceLayout layout = Ibug68Layout();
  for (size_t i = 0; i + 1 < layout.brows.size(); ++i)
    if (i + 1 != layout.brows.size() / 2)  // from one brow to the other is no brow
      cv::line(image, p[layout.brows[i]] + cv::Point2d(0, -lift),
               p[layout.brows[i + 1]] + cv::Point2d(0, -lift), colour, thickness);
}

// The darkest of `image` (its grey) along each brow of `p` moved up by `lift`, a few pixels
// either side, inside `face` (outside it the frame is the frame).
double DarkestAlongBrows(const cv::Mat& image, const Points& p, double lift,
                         const SynthesizedFace& face) {
  cv::Mat grey, line = cv::Mat::zeros(image.size(), CV_8U), inside = line.clone();
  std::vector<cv::Point> outline;
  for (int k : face.outline) outline.emplace_back(face.points[k]);
  cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{outline}, 255);
  inside(face.roi) &= face.mask > 0;  // and where it is textured
  cv::erode(inside, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  DrawRaisedBrows(line, p, lift, 255, 3);
  double darkest = 0;
  cv::minMaxLoc(grey, &darkest, nullptr, nullptr, nullptr, line & inside);
  return darkest;
}

// Brows tracked below themselves: the frame's brows this share of the eyes' distance above
// their points. Over them the darkest grey stays within kBrowTolerance of the skin's (about
// 160; the brows are drawn about 45, and showed about 50 through the band before they were
// looked for in the frame).
constexpr double kRaisedBrows = 0.2, kSkinGrey = 160, kBrowTolerance = 45;

// A cheek, well inside the face: below the left eye, beside the nose.
cv::Point Cheek(const Points& p) { return cv::Point(0.5 * p[40] + 0.3 * p[31] + 0.2 * p[48]); }

}  // namespace

TEST_CASE("Compositing changes the face and nothing outside its outline", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {10, 0, 0}, 2.0, {200, 200});
  const SynthesizedFace face = FlatFace(points, canvas, {40, 90, 200});
  cv::Mat original(canvas, CV_8UC3);
  cv::randu(original, 0, 255);
  for (BlendMode mode : {BlendMode::kFeather, BlendMode::kPoisson}) {
    for (bool correct : {false, true}) {
      INFO("mode " << int(mode) << " colour " << correct);
      cv::Mat image = original.clone();
      CompositeOptions options;
      options.mode = mode;
      options.color_correct = options.match_grain = options.occlusion = correct;
      const CompositeResult r = CompositeFace(image, face, points, Ibug68Layout(), options);
      REQUIRE_FALSE(r.roi.empty());
      // Outside the outline polygon every pixel is the original's, exactly.
      cv::Mat inside = cv::Mat::zeros(canvas, CV_8U);
      std::vector<cv::Point> polygon;
      for (int i : Ibug68Outline()) polygon.emplace_back(cv::Point(points[i]));
      cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{polygon}, 255);
      cv::dilate(inside, inside, cv::Mat(), {-1, -1}, 1);
      cv::Mat diff;
      cv::absdiff(image, original, diff);
      cv::Mat changed;
      cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
      changed.setTo(0, inside);
      CHECK(cv::countNonZero(changed) == 0);
      // The centre of the face was replaced.
      const cv::Point nose(points[30]);
      CHECK(cv::norm(cv::Vec3d(diff.at<cv::Vec3b>(nose))) > 20);
    }
  }
  // Feathering: alpha rises from 0 at the outline to 1 inside, over a share of the face.
  cv::Mat image = original.clone();
  const CompositeResult r = CompositeFace(image, face, points, Ibug68Layout(), {});
  double lo = 0, hi = 0;
  cv::minMaxLoc(r.alpha, &lo, &hi);
  CHECK(lo == 0);
  CHECK(hi == Approx(1).margin(1e-3));
  // Opacity scales alpha (fades), and 0 changes nothing.
  image = original.clone();
  CompositeFace(image, face, points, Ibug68Layout(), {}, 0.0);
  CHECK(cv::norm(image, original, cv::NORM_INF) == 0);
  // The face's own opacity (the forehead band's fade) scales alpha over the fade's upper part
  // and holds it at 1 below.
  SynthesizedFace faded = face;
  faded.mask.setTo(64, faded.mask > 0);
  image = original.clone();
  const CompositeResult part = CompositeFace(image, faded, points, Ibug68Layout(), {});
  cv::minMaxLoc(part.alpha, &lo, &hi);
  CHECK(hi == Approx(64.0 / 255 / 0.6).margin(1e-3));
  faded.mask.setTo(200, faded.mask > 0);
  const CompositeResult full = CompositeFace(image, faded, points, Ibug68Layout(), {});
  cv::minMaxLoc(full.alpha, &lo, &hi);
  CHECK(hi == Approx(1).margin(1e-3));
}

TEST_CASE("The face takes the performer's skin tone, measured on skin only", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 200});
  const SynthesizedFace face = FlatFace(points, canvas, {60, 110, 200});  // orange skin
  // The performer: pale pink skin, with dark red lips and dark eyes that are not skin.
  cv::Mat performer(canvas, CV_8UC3, cv::Scalar(175, 180, 215));
  auto fill = [&](std::initializer_list<int> idx, cv::Scalar colour) {
    std::vector<cv::Point> poly;
    for (int k : idx) poly.emplace_back(points[k]);
    cv::fillPoly(performer, std::vector<std::vector<cv::Point>>{poly}, colour);
  };
  fill({48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59}, {40, 30, 140});
  fill({36, 37, 38, 39, 40, 41}, {30, 30, 30});
  fill({42, 43, 44, 45, 46, 47}, {30, 30, 30});
  cv::Mat image = performer.clone();
  CompositeFace(image, face, points, Ibug68Layout(), {});
  const cv::Vec3d want = LabAt(performer, Cheek(points)), got = LabAt(image, Cheek(points));
  INFO("performer Lab " << want << ", output " << got);
  CHECK(cv::norm(want - got) < 3.0);  // CIE76
  // Without colour correction it stays orange.
  image = performer.clone();
  CompositeOptions plain;
  plain.color_correct = false;
  CompositeFace(image, face, points, Ibug68Layout(), plain);
  CHECK(cv::norm(want - LabAt(image, Cheek(points))) > 15.0);
}

TEST_CASE("The face's sharpness and grain follow the performer's skin", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 200});
  cv::Mat sharp(canvas, CV_8UC3);
  cv::randn(sharp, cv::Scalar(120, 140, 180), cv::Scalar::all(18));  // a sharp, grainy photo
  cv::Mat soft(canvas, CV_8UC3);
  cv::randn(soft, cv::Scalar(120, 140, 180), cv::Scalar::all(18));
  cv::GaussianBlur(soft, soft, {0, 0}, 1.0);  // a soft webcam frame
  auto energy = [&](const cv::Mat& image) {
    cv::Mat grey, blurred;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(grey, CV_32F);
    cv::GaussianBlur(grey, blurred, {0, 0}, 1.0);
    cv::Scalar m, s;
    const cv::Rect cheek(Cheek(points) - cv::Point(10, 10), cv::Size(20, 20));
    cv::meanStdDev(grey(cheek) - blurred(cheek), m, s);
    return s[0];
  };
  for (const bool sharp_face : {true, false}) {
    INFO((sharp_face ? "sharp photo on a soft frame" : "clean photo on a grainy frame"));
    const cv::Mat frame = sharp_face ? soft : sharp;
    const SynthesizedFace face =
        sharp_face ? TexturedFace(points, sharp) : FlatFace(points, canvas, {120, 140, 180});
    cv::Mat image = frame.clone();
    CompositeFace(image, face, points, Ibug68Layout(), {});
    const double ratio = energy(image) / energy(frame);
    INFO("high-frequency ratio " << ratio);
    CHECK(ratio > 0.7);
    CHECK(ratio < 1.4);
  }
}

TEST_CASE("What covers the performer's skin stays in front of the face", "[composite]") {
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 200});
  const SynthesizedFace face = FlatFace(points, canvas, {90, 120, 190});
  cv::Mat performer(canvas, CV_8UC3, cv::Scalar(150, 160, 200));
  cv::randn(performer, cv::Scalar(150, 160, 200), cv::Scalar::all(4));
  // A dark bar across a cheek (a glasses' frame, a strand of hair).
  const cv::Point cheek = Cheek(points);
  cv::rectangle(performer, cv::Rect(cheek.x - 30, cheek.y - 3, 60, 6), cv::Scalar(20, 20, 25), -1);
  cv::Mat image = performer.clone();
  CompositeFace(image, face, points, Ibug68Layout(), {});
  CHECK(cv::norm(cv::Vec3d(image.at<cv::Vec3b>(cheek)), cv::Vec3d(20, 20, 25)) < 12);
  // Without it, the face covers the bar.
  image = performer.clone();
  CompositeOptions options;
  options.occlusion = false;
  CompositeFace(image, face, points, Ibug68Layout(), options);
  CHECK(cv::norm(cv::Vec3d(image.at<cv::Vec3b>(cheek)), cv::Vec3d(20, 20, 25)) > 60);
}

TEST_CASE("The performer's brows above their points do not show beside the subject's",
          "[composite]") {
  // Heavy or made-up brows are often tracked along their lower edge or below it: the frame's
  // brows lie above the points, where the face's band fades, and must not show through it.
  const cv::Size canvas(400, 400);
  const Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 220});
  const FaceLayout layout = Ibug68Layout();
  const double unit = EyeDistance(points, layout);
  const double lift = kRaisedBrows * unit;
  const SynthesizedFace face = FlatFaceWithForehead(points, canvas, {120, 150, 205});
  cv::Mat performer;
  performer.create(canvas, CV_8UC3);
  cv::randn(performer, cv::Scalar(140, 160, 210), cv::Scalar::all(4));
  const cv::Scalar brow_colour(40, 45, 60);
  DrawRaisedBrows(performer, points, lift, brow_colour, int(0.12 * unit));
  INFO("eyes' distance " << unit << " px, the brows " << lift << " px above their points");
  REQUIRE(DarkestAlongBrows(performer, points, lift, face) < 70);
  cv::Mat image = performer.clone();
  CompositeFace(image, face, points, layout, {});
  // Skin, about: the band shows the subject's or the performer's forehead, not a brow.
  const double skin =
      cv::mean(image(cv::Rect(cv::Point(points[27]) + cv::Point(-3, -3), cv::Size(7, 7))))[1];
  INFO("darkest along the raised brows " << DarkestAlongBrows(image, points, lift, face)
                                         << ", skin ~" << skin);
  CHECK(DarkestAlongBrows(image, points, lift, face) > kSkinGrey - kBrowTolerance);

  SECTION("A fringe of hair over the forehead is not taken for a brow") {
    // Hair from above the band down to the raised brows' height: cover, kept in front.
    cv::Mat fringe = performer.clone();
    const cv::Point top(int(points[19].x), int(points[19].y - lift - 0.8 * unit));
    cv::rectangle(fringe, cv::Rect(top, cv::Point(int(points[24].x), int(points[19].y - lift))),
                  brow_colour, -1);
    image = fringe.clone();
    CompositeFace(image, face, points, layout, {});
    const cv::Point in_fringe(int(0.5 * (points[19].x + points[24].x)),
                              int(points[19].y - lift - 0.1 * unit));
    CHECK(cv::norm(cv::Vec3d(image.at<cv::Vec3b>(in_fringe)), cv::Vec3d(40, 45, 60)) < 30);
  }
}

}  // namespace retarget

namespace retarget {
namespace {

// Glasses drawn on a performer: a rim about each eye (an ellipse 1.0 by 0.85 eye widths,
// `thickness` px, `colour`) and a bridge between them at the eyes' height, with a
// reflection on each lens (a pale green patch below the eye). `rims`: where the frames are.
void DrawGlasses(cv::Mat& image, const Points& p, cv::Scalar colour, int thickness, cv::Mat* rims,
                 double tall = 0.85) {
  *rims = cv::Mat::zeros(image.size(), CV_8U);
  std::array<cv::Point2d, 2> centres;
  double width = 0;
  for (int e = 0; e < 2; ++e) {
    const int first = e == 0 ? 36 : 42;
    centres[e] = 0.5 * (p[first] + p[first + 3]);
    width = cv::norm(p[first + 3] - p[first]);
    const cv::Point2d below = centres[e] + cv::Point2d(0, 0.5 * width);
    cv::rectangle(image,
                  cv::Rect(cv::Point(below - cv::Point2d(0.4 * width, 0.1 * width)),
                           cv::Size(int(0.8 * width), int(0.2 * width))),
                  cv::Scalar(150, 200, 150), -1);
  }
  for (int e = 0; e < 2; ++e)
    cv::ellipse(*rims, cv::Point(centres[e]), cv::Size(int(1.0 * width), int(tall * width)), 0, 0,
                360, 255, thickness);
  const double inner = 1.0 * width;
  cv::line(*rims, cv::Point(centres[0] + cv::Point2d(inner, 0)),
           cv::Point(centres[1] - cv::Point2d(inner, 0)), 255, thickness);
  image.setTo(colour, *rims);
}

// The mean absolute difference of two images over `where`, per channel.
double MeanDifference(const cv::Mat& a, const cv::Mat& b, const cv::Mat& where) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff, where);
  return (m[0] + m[1] + m[2]) / 3;
}

// Frames kept whole: within this many levels of the input on them (the bound).
constexpr double kKeptWhole = 4;
// The subject's face where nothing covers it: within this many levels of it.
constexpr double kSubjectShows = 12;

// A performer's skin with sensor noise, and the subject's flat face on the mean face's points.
struct GlassesScene {
  cv::Size canvas{400, 400};
  Points points = ProjectFace(Ibug68MeanFace(), {}, 2.0, {200, 210});
  cv::Scalar face_colour{90, 120, 190};
  SynthesizedFace face = FlatFace(points, canvas, face_colour);
  cv::Mat performer;
  GlassesScene() {
    performer.create(canvas, CV_8UC3);
    cv::randn(performer, cv::Scalar(150, 160, 200), cv::Scalar::all(4));
  }
  // The face composited `frames` times over `image` (the glasses' presence is followed).
  cv::Mat Composited(const cv::Mat& image, const CompositeOptions& options = {},
                     int frames = 3) const {
    CompositeState state;
    cv::Mat out;
    for (int f = 0; f < frames; ++f) {
      out = image.clone();
      CompositeFace(out, face, points, Ibug68Layout(), options, 1.0, &state);
    }
    return out;
  }
  // The rims below the eyes' line, inside the face and clear of its edge: what must be kept.
  cv::Mat Checked(const cv::Mat& rims) const {
    cv::Mat lower = rims.clone();
    lower(cv::Rect(0, 0, canvas.width, int(points[41].y + 4))) = 0;
    return lower;
  }
};

}  // namespace

TEST_CASE("The performer's glasses are kept whole over the subject's face, the lenses clear",
          "[composite][glasses]") {
  const FaceLayout layout = Ibug68Layout();
  for (const auto& [colour, thickness] :
       {std::pair{cv::Scalar(30, 30, 35), 2}, std::pair{cv::Scalar(60, 150, 200), 2},
        std::pair{cv::Scalar(225, 225, 230), 3}}) {
    GlassesScene scene;
    cv::Mat rims;
    DrawGlasses(scene.performer, scene.points, colour, thickness, &rims);
    INFO("rims " << colour << ", " << thickness << " px");
    const cv::Mat image = scene.Composited(scene.performer);
    const cv::Mat kept = scene.Checked(rims);
    CHECK(MeanDifference(image, scene.performer, kept) <= kKeptWhole);
    // The reflections on the lenses are not cover: the subject's face shows there as it does
    // over a performer without glasses.
    cv::Mat reflection;
    cv::inRange(scene.performer, cv::Scalar(140, 190, 140), cv::Scalar(160, 210, 160), reflection);
    cv::erode(reflection, reflection, cv::Mat(), {-1, -1}, 2);
    REQUIRE(cv::countNonZero(reflection) > 50);
    const GlassesScene without;
    const cv::Mat bare = without.Composited(without.performer);
    CHECK(MeanDifference(image, bare, reflection) <= kSubjectShows);

    SECTION("composite.glasses: remove leaves them out of the face") {
      CompositeOptions options;
      options.glasses = GlassesMode::kRemove;
      CHECK(MeanDifference(scene.Composited(scene.performer, options), bare, kept) <=
            kSubjectShows);
    }
  }
}

TEST_CASE("Wrinkles and lashes about a performer's eyes are not taken for glasses",
          "[composite][glasses]") {
  // Short thin dark lines: crow's feet beside the eyes, a crease under each.
  GlassesScene scene;
  cv::Mat lines = cv::Mat::zeros(scene.canvas, CV_8U);
  const Points& p = scene.points;
  for (const auto& [corner, out] : {std::pair{36, -1.0}, std::pair{45, 1.0}})
    for (double dy : {-6.0, 0.0, 6.0})
      cv::line(lines, cv::Point(p[corner] + cv::Point2d(out * 6, dy * 0.5)),
               cv::Point(p[corner] + cv::Point2d(out * 20, dy * 1.5)), 255, 1);
  for (int e : {40, 47})
    cv::line(lines, cv::Point(p[e] + cv::Point2d(-10, 9)), cv::Point(p[e] + cv::Point2d(10, 9)),
             255, 1);
  scene.performer.setTo(cv::Scalar(90, 95, 120), lines);
  CompositeState state;
  for (int frame = 0; frame < 3; ++frame) {
    cv::Mat image = scene.performer.clone();
    CompositeFace(image, scene.face, scene.points, Ibug68Layout(), {}, 1.0, &state);
  }
  CHECK(composite::GlassesPresence(state.glasses) == 0);
}

TEST_CASE("A rim that runs in front of a performer's brows is kept there too",
          "[composite][glasses]") {
  // Low lenses whose tops cross thick dark brows: the performer's brows are erased where the
  // subject's face leaves them uncovered, and the rims in front of them must stay.
  GlassesScene scene;
  const Points& p = scene.points;
  const double unit = cv::norm(0.5 * (p[36] + p[39]) - 0.5 * (p[42] + p[45]));
  cv::Mat brows = cv::Mat::zeros(scene.canvas, CV_8U), rims;
  for (int first : {17, 22}) {
    std::vector<cv::Point> line;
    for (int k = first; k < first + 5; ++k) line.emplace_back(p[k]);
    cv::polylines(brows, std::vector<std::vector<cv::Point>>{line}, false, 255, int(0.12 * unit));
  }
  scene.performer.setTo(cv::Scalar(40, 45, 60), brows);
  const double eye_to_brow = 0.5 * (p[37].y + p[44].y) - 0.5 * (p[19].y + p[24].y);
  const double width = cv::norm(p[39] - p[36]);
  DrawGlasses(scene.performer, scene.points, cv::Scalar(200, 200, 205), 2, &rims,
              (eye_to_brow + 0.15 * width) / width);
  const cv::Mat image = scene.Composited(scene.performer);
  // The rims where they run in front of the brows: kept whole.
  const cv::Mat top = rims & brows;
  REQUIRE(cv::countNonZero(top) > 30);
  CHECK(MeanDifference(image, scene.performer, top) <= kKeptWhole);
}

}  // namespace retarget
