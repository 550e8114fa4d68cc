// retarget render and retarget rig on rigs made at test time: the binary end to end.
// With RETARGET_TEST_PICTURES=<folder>, the pictures are kept there to look at.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <fstream>

#include "stages/rig/pts_io.h"
#include "stages/rig/rig.h"
#include "tests/testing/helpers.h"
#include "tests/testing/synthetic_rig.h"
#include "tests/testing/test_photos.h"

namespace retarget {
using namespace testing;

namespace {

void Keep(const std::string& path, const std::string& name) {
  if (const char* dir = std::getenv("RETARGET_TEST_PICTURES"))
    fs::copy_file(path, fs::path(dir) / name, fs::copy_options::overwrite_existing);
}

// A reference photo for `render --reference`: `photo` as dir/reference.png, its points moved
// by `shift` as dir/`points` in the rig's convention (0-based); the image's path.
std::string WriteReference(const TempDir& dir, const TestPhoto& photo, const std::string& points,
                           cv::Point2d shift = {}) {
  const std::string image = dir / "reference.png";
  REQUIRE(cv::imwrite(image, photo.image));
  Points moved = photo.points;
  for (auto& p : moved) p += shift;
  WritePts(dir / points, moved, 0);
  return image;
}

}  // namespace

TEST_CASE("rig check prints each photo's angles and draws a contact sheet", "[cli][rig]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const CommandResult r =
      RunRetarget({"rig", "check", rig.string(), "--preview", dir / "sheet.png"});
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("2 photos, 1 expressions (neutral), 68 points (ibug68)") != std::string::npos);
  CHECK(r.out.find("head angles from mean face") != std::string::npos);
  CHECK(r.out.find("a.png") != std::string::npos);
  const cv::Mat sheet = cv::imread(dir / "sheet.png");
  CHECK(sheet.rows == 320);
  Keep(dir / "sheet.png", "sheet.png");
  // The two photos' yaws are mirror images of each other.
  const auto yaw_of = [&](const std::string& file) {
    const size_t at = r.out.find(file);
    return std::stod(r.out.substr(r.out.find("neutral", at) + 7, 10));
  };
  CHECK(yaw_of("a.png") == Approx(-yaw_of("b.png")).margin(0.5));
  // A broken rig: exit 2 naming the file.
  fs::remove(rig / "b.pts");
  std::ofstream(rig / "b.pts") << "version: 1\nn_points: 3\n{\n1 2\n3 4\n5 6\n}\n";
  const CommandResult bad = RunRetarget({"rig", "check", rig.string()});
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("b.pts has 3 points") != std::string::npos);
}

TEST_CASE("render at angles: a face centred on the canvas, turning as asked", "[cli][render]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  double previous_nose_x = -1e9;
  for (int yaw : {-30, 0, 30}) {
    INFO("yaw " << yaw);
    const std::string out = dir / ("yaw" + std::to_string(yaw) + ".png");
    const std::string pts = dir / ("yaw" + std::to_string(yaw) + ".pts");
    const CommandResult r =
        RunRetarget({"render", "--rig", rig.string(), "--yaw", std::to_string(yaw), "--pitch", "0",
                     "--roll", "0", "--size", "640x640", "-o", out, "--points-out", pts});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const cv::Mat image = cv::imread(out, cv::IMREAD_UNCHANGED);
    REQUIRE(image.type() == CV_8UC4);
    CHECK(image.size() == cv::Size(640, 640));
    std::vector<cv::Mat> channels;
    cv::split(image, channels);
    CHECK(cv::countNonZero(channels[3]) > 640 * 640 / 20);  // a face, not a speck
    const Points points = ReadPts(pts, 0);  // the rig's convention (points_origin: 0)
    REQUIRE(points.size() == 68);
    // Positive yaw moves the nose tip toward image right, relative to the face outline.
    const double nose = points[30].x - (points[0].x + points[16].x) / 2;
    CHECK(nose > previous_nose_x);
    previous_nose_x = nose;
    Keep(out, "render_yaw" + std::to_string(yaw) + ".png");
  }
}

TEST_CASE("A triangle file in either winding, or mixed, draws the same face", "[cli][render]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::vector<Triangle> mesh = LoadRig(rig.string()).triangles;  // the automatic one
  std::ofstream reversed(rig / "reversed.txt"), mixed(rig / "mixed.txt");
  for (size_t j = 0; j < mesh.size(); ++j) {
    const Triangle& t = mesh[j];
    reversed << t[0] << " " << t[2] << " " << t[1] << "\n";
    mixed << t[0] << " " << (j % 2 ? t[2] : t[1]) << " " << (j % 2 ? t[1] : t[2]) << "\n";
  }
  reversed.close(), mixed.close();
  auto render = [&](const std::string& name) {
    const std::string out = dir / (name + ".png");
    const CommandResult r = RunRetarget({"render", "--rig", rig.string(), "--yaw", "15", "--size",
                                         "400x400", "-o", out, "--overwrite"});
    INFO(name << ": " << r.err);
    REQUIRE(r.exit_code == 0);
    return cv::imread(out, cv::IMREAD_UNCHANGED);
  };
  const cv::Mat automatic = render("auto");
  const std::string yaml = (rig / "rig.yaml").string();
  for (const std::string file : {"reversed.txt", "mixed.txt"}) {
    INFO(file);
    std::ifstream in(yaml);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t at = text.find("triangles: ");
    const size_t end = at == std::string::npos ? at : text.find('\n', at);
    text = at == std::string::npos ? text + "triangles: " + file + "\n"
                                   : text.replace(at, end - at, "triangles: " + file);
    std::ofstream(yaml) << text;
    const cv::Mat drawn = render(file);
    REQUIRE(drawn.size() == automatic.size());
    CHECK(cv::norm(drawn, automatic, cv::NORM_L1) / double(drawn.total()) < 0.5);
  }
}

TEST_CASE("A render that draws nothing fails, saying why", "[cli][render]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const std::string reference =
      WriteReference(dir, LoadTestPhoto(kShippedPhoto), "far.pts", {5000, 0});
  const std::string far = dir / "far.pts";
  const CommandResult r = RunRetarget({"render", "--rig", rig.string(), "--reference", reference,
                                       "--reference-points", far, "-o", dir / "x.png"});
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("nothing was drawn: the face is outside the picture") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "x.png"));
}

TEST_CASE("render onto a reference photo at its pose, composited", "[cli][render]") {
  TempDir dir;
  const auto rig = WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  // The reference: the shipped portrait, its points in the rig's convention (0-based).
  const TestPhoto photo = LoadTestPhoto(kShippedPhoto);
  const std::string reference_file = WriteReference(dir, photo, "reference.pts");
  const std::string reference_pts = dir / "reference.pts";
  const std::string out = dir / "onto.jpg";
  const CommandResult r =
      RunRetarget({"render", "--rig", rig.string(), "--reference", reference_file,
                   "--reference-points", reference_pts, "-o", out});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const cv::Mat reference = photo.image;
  const cv::Mat result = cv::imread(out);
  REQUIRE(result.size() == reference.size());
  // The face changed; far from it nothing did (beyond JPEG's noise).
  const Points& ref_pts = photo.points;
  std::vector<cv::Point2f> as_float(ref_pts.begin(), ref_pts.end());
  const cv::Rect face = cv::boundingRect(as_float);
  cv::Mat diff;
  cv::absdiff(reference, result, diff);
  CHECK(cv::mean(diff(face))[1] > 5);
  cv::Mat outside = cv::Mat::ones(reference.size(), CV_8U) * 255;
  cv::rectangle(outside, face + cv::Size(0, 0) - cv::Point(20, 20) + cv::Size(40, 40), 0, -1);
  CHECK(cv::mean(diff, outside)[1] < 2.5);
  Keep(out, "render_onto_astronaut.jpg");
  // The points written back are in the rig's convention too, and 300-W files are read as
  // 1-based when told: the same face either way.
  const std::string out_pts = dir / "face.pts", pts300 = dir / "reference300.pts";
  WritePts(pts300, photo.points, 1);
  REQUIRE(RunRetarget({"render", "--rig", rig.string(), "--reference", reference_file,
                       "--reference-points",
                       reference_file.substr(0, reference_file.size() - 4) + ".pts", "-o",
                       dir / "again.jpg", "--points-out", out_pts})
              .exit_code == 0);
  REQUIRE(RunRetarget({"render", "--rig", rig.string(), "--reference", reference_file,
                       "--reference-points", pts300, "--points-origin", "1", "-o",
                       dir / "again300.jpg", "--points-out", dir / "face300.pts"})
              .exit_code == 0);
  const Points zero_based = ReadPts(out_pts, 0), one_based = ReadPts(dir / "face300.pts", 1);
  CHECK(MaxError(zero_based, one_based) < 1e-3);

  // Bad requests: exit 2 for usage, 1 for inputs; nothing is written.
  CHECK(RunRetarget({"render", "--rig", rig.string(), "-o", dir / "x.png"}).exit_code == 2);
  CHECK(RunRetarget({"render", "--rig", rig.string(), "--yaw", "10", "--expression", "smile=1",
                     "-o", dir / "x.png"})
            .err.find("'smile' is not an expression of the rig (neutral)") != std::string::npos);
  std::ofstream(dir / "three.pts") << "version: 1\nn_points: 68\n{\n"
                                   <<
      [] {
        std::string s;
        for (int k = 0; k < 68; ++k) s += k < 3 ? "100 100\n" : "-1 -1\n";
        return s;
      }() << "}\n";
  const CommandResult few =
      RunRetarget({"render", "--rig", rig.string(), "--reference", reference_file,
                   "--reference-points", dir / "three.pts", "-o", dir / "x.png"});
  CHECK(few.exit_code == 1);
  CHECK(few.err.find("3 known points; at least 4 are needed") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "x.png"));
  const CommandResult exists =
      RunRetarget({"render", "--rig", rig.string(), "--yaw", "0", "-o", out});
  CHECK(exists.exit_code == 1);
  CHECK(exists.err.find("already exists") != std::string::npos);
}

}  // namespace retarget

namespace retarget {

TEST_CASE("rig landmarks writes the points of photos that have none", "[cli][rig]") {
  TempDir dir;
  const auto rig = testing::WriteMirrorRig(dir.path() / "rig", kGeneratedPhoto);
  const Points annotated = ReadPts((rig / "b.pts").string(), 0);
  fs::remove(rig / "b.pts");
  const testing::CommandResult check = testing::RunRetarget({"rig", "check", rig.string()});
  CHECK(check.exit_code == 0);  // rig check detects them too, without writing
  CHECK(check.out.find("(points detected)") != std::string::npos);
  CHECK_FALSE(fs::exists(rig / "b.pts"));
  const testing::CommandResult r = testing::RunRetarget({"rig", "landmarks", rig.string()});
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("b.png: 68 points detected, written to b.pts") != std::string::npos);
  const Points detected = ReadPts((rig / "b.pts").string(), 0);
  REQUIRE(detected.size() == 68);
  double sum = 0;
  for (int k = 0; k < 68; ++k) sum += cv::norm(detected[k] - annotated[k]);
  CHECK(sum / 68 < 15.0);  // px, on a face about 270 px wide
  const testing::CommandResult again = testing::RunRetarget({"rig", "landmarks", rig.string()});
  CHECK(again.out.find("every photo has its points already") != std::string::npos);
}

}  // namespace retarget
