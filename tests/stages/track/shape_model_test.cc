// ShapeModel against dlib's own shape_predictor, and the detector serialized at build time
// against dlib's get_frontal_face_detector(): the faster loading must not change an answer.
#include "stages/track/shape_model.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <sstream>

#include "base/error.h"
#include "stages/track/landmark_detector.h"
#include "tests/testing/helpers.h"
#include "tests/testing/test_photos.h"

namespace retarget {

namespace {

// dlib gives whole pixels (it rounds its float shape), ShapeModel the float shape itself: the
// two agree when ShapeModel's point rounds to dlib's.
constexpr double kRounding = 0.5 + 1e-4;

struct Agreement {
  int points = 0, rounded_alike = 0;
  double worst_px = 0;
};

void Compare(const dlib::shape_predictor& dlib_model, const ShapeModel& model, const cv::Mat& gray,
             const cv::Rect& box, Agreement& a) {
  const dlib::full_object_detection want =
      dlib_model(dlib::cv_image<unsigned char>(gray),
                 dlib::rectangle(box.x, box.y, box.x + box.width - 1, box.y + box.height - 1));
  const Points got = model.Predict(gray, box);
  REQUIRE(got.size() == want.num_parts());
  for (size_t i = 0; i < got.size(); ++i) {
    const double dx = got[i].x - double(want.part(i).x()), dy = got[i].y - double(want.part(i).y());
    a.worst_px = std::max({a.worst_px, std::abs(dx), std::abs(dy)});
    a.points++;
    if (std::abs(dx) <= kRounding && std::abs(dy) <= kRounding) a.rounded_alike++;
  }
}

// The four real photos in grey, each with the box of dlib's detector around its face.
struct PhotoFace {
  std::string name;
  cv::Mat gray;
  cv::Rect box;
};
std::vector<PhotoFace> PhotoFaces() {
  auto detector = dlib::get_frontal_face_detector();
  std::vector<PhotoFace> faces;
  for (const std::string& name : testing::RealPhotos()) {
    PhotoFace face{name, {}, {}};
    cv::cvtColor(testing::LoadTestPhoto(name).image, face.gray, cv::COLOR_BGR2GRAY);
    const auto found = detector(dlib::cv_image<unsigned char>(face.gray));
    INFO(name);
    REQUIRE_FALSE(found.empty());
    const dlib::rectangle& f = found.front();
    face.box = cv::Rect(int(f.left()), int(f.top()), int(f.width()), int(f.height()));
    faces.push_back(std::move(face));
  }
  return faces;
}

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// A small random model built and written by dlib: 5 points, 3 cascades of 12 trees of
// depth 3 comparing 40 pixels each.
std::string SmallDlibModel(std::mt19937& rng, dlib::shape_predictor* out = nullptr) {
  std::uniform_real_distribution<float> unit(0.f, 1.f), around(-0.2f, 1.2f), step(-0.02f, 0.02f);
  std::uniform_real_distribution<float> thresh(-60.f, 60.f);
  constexpr int kParts = 5, kPixels = 40, kDepth = 3;
  dlib::matrix<float, 0, 1> initial(2 * kParts);
  for (long i = 0; i < initial.size(); ++i) initial(i) = 0.2f + 0.6f * unit(rng);
  std::vector<std::vector<dlib::impl::regression_tree>> forests(3);
  std::vector<std::vector<dlib::vector<float, 2>>> pixels(3);
  for (size_t c = 0; c < forests.size(); ++c) {
    for (int p = 0; p < kPixels; ++p) pixels[c].emplace_back(around(rng), around(rng));
    for (int t = 0; t < 12; ++t) {
      dlib::impl::regression_tree tree;
      for (int s = 0; s < (1 << kDepth) - 1; ++s)
        tree.splits.push_back({rng() % kPixels, rng() % kPixels, thresh(rng)});
      for (int l = 0; l < (1 << kDepth); ++l) {
        dlib::matrix<float, 0, 1> leaf(2 * kParts);
        for (long i = 0; i < leaf.size(); ++i) leaf(i) = step(rng);
        tree.leaf_values.push_back(leaf);
      }
      forests[c].push_back(tree);
    }
  }
  const dlib::shape_predictor model(initial, forests, pixels);
  if (out) *out = model;
  std::ostringstream bytes;
  dlib::serialize(model, bytes);
  return bytes.str();
}

}  // namespace

TEST_CASE("ShapeModel predicts dlib's 68 points from dlib's own model file", "[track][landmarks]") {
  const std::string model_path = LandmarkModelPath();
  dlib::shape_predictor dlib_model;
  dlib::deserialize(model_path) >> dlib_model;
  const ShapeModel model = ShapeModel::Read(model_path);
  REQUIRE(model.NumParts() == 68);
  REQUIRE(model.NumCascades() == 15);

  std::mt19937 rng(5);
  std::uniform_int_distribution<int> shift(-12, 12);
  Agreement agreement;
  for (const PhotoFace& face : PhotoFaces()) {
    INFO(face.name);
    const cv::Rect& f = face.box;
    // The detector's box and boxes moved and resized around it, as the tracker seeds them.
    for (int k = 0; k < 12; ++k) {
      const int grow = k ? shift(rng) : 0;
      const cv::Rect box(f.x + (k ? shift(rng) : 0) - grow, f.y + (k ? shift(rng) : 0) - grow,
                         f.width + 2 * grow, f.height + 2 * grow);
      Compare(dlib_model, model, face.gray, box, agreement);
    }
  }
  INFO("points " << agreement.points << ", rounded alike " << agreement.rounded_alike << ", worst "
                 << agreement.worst_px << " px");
  // A tie in rounding a feature pixel's position can send one tree down another branch:
  // rare, and then a fraction of a pixel.
  CHECK(agreement.rounded_alike >= agreement.points * 99 / 100);
  CHECK(agreement.worst_px < 1.5);
}

TEST_CASE("ShapeModel evaluates a random dlib model as dlib does", "[track][landmarks]") {
  std::mt19937 rng(11);
  dlib::shape_predictor dlib_model;
  const std::string bytes = SmallDlibModel(rng, &dlib_model);
  const testing::TempDir dir;
  Write(dir / "small.dat", bytes);
  const ShapeModel model = ShapeModel::Read(dir / "small.dat");
  CHECK(model.NumParts() == 5);
  CHECK(model.NumCascades() == 3);

  Agreement agreement;
  std::uniform_int_distribution<int> pos(-20, 100), size(20, 140);
  for (int k = 0; k < 200; ++k) {
    cv::Mat gray(120, 160, CV_8UC1);
    cv::randu(gray, 0, 256);
    cv::GaussianBlur(gray, gray, {0, 0}, 2.0);  // neighbours alike, as in a photo
    Compare(dlib_model, model, gray, cv::Rect(pos(rng), pos(rng), size(rng), size(rng)), agreement);
  }
  INFO("points " << agreement.points << ", rounded alike " << agreement.rounded_alike);
  CHECK(agreement.rounded_alike >= agreement.points * 98 / 100);
}

TEST_CASE("ShapeModel refuses a model file that is damaged", "[track][landmarks][row17]") {
  std::mt19937 rng(3);
  const std::string good = SmallDlibModel(rng);
  const testing::TempDir dir;
  const std::string path = dir / "model.dat";
  auto read = [&](const std::string& bytes) {
    Write(path, bytes);
    return ShapeModel::Read(path);
  };
  for (const size_t cut :
       {size_t{0}, size_t{1}, good.size() / 3, good.size() / 2, good.size() - 1}) {
    INFO("cut at " << cut);
    CHECK_THROWS_WITH(read(good.substr(0, cut)), Catch::Contains("ends early"));
  }
  std::string bad = good;
  bad[1] = 2;  // version 2
  CHECK_THROWS_WITH(read(bad), Catch::Contains("version"));
  bad = good;
  bad[6] = '4';  // the mean shape's first float, in dlib's old text format
  CHECK_THROWS_WITH(read(bad), Catch::Contains("old text format"));
  // Version 1, then a mean shape of 3 values (not pairs), then one of 2 columns.
  CHECK_THROWS_WITH(read(std::string("\x01\x01\x01\x03\x01\x01") + std::string(12, '\x01')),
                    Catch::Contains("odd size"));
  CHECK_THROWS_WITH(read("\x01\x01\x01\x02\x01\x02" + std::string(12, '\x01')),
                    Catch::Contains("wrong size"));
  // A count of trees the file could not hold.
  CHECK_THROWS_WITH(
      read("\x01\x01\x01\x02\x01\x01" + std::string(8, '\x01') + "\x04\xff\xff\xff\x7f"),
      Catch::Contains("implausible number of cascades"));
  CHECK_THROWS(ShapeModel::Read(dir / "missing.dat"));

  // Through the detector: a RunError naming the file.
  Write(path, good.substr(0, good.size() / 2));
  CHECK_THROWS_WITH(LandmarkDetector68(path),
                    Catch::Contains(path + ": not a usable landmark model"));
  Write(path, good);
  CHECK_THROWS_WITH(LandmarkDetector68(path), Catch::Contains("has 5 points, not 68"));
}

namespace {

// The same points, exactly, from two models on `gray` in boxes around `box`.
void CheckSamePredictions(const ShapeModel& a, const ShapeModel& b, const cv::Mat& gray,
                          const cv::Rect& box, std::mt19937& rng) {
  std::uniform_int_distribution<int> shift(-12, 12);
  for (int k = 0; k < 6; ++k) {
    const cv::Rect moved(box.x + shift(rng), box.y + shift(rng), box.width + shift(rng),
                         box.height + shift(rng));
    const Points pa = a.Predict(gray, moved), pb = b.Predict(gray, moved);
    REQUIRE(pa.size() == pb.size());
    for (size_t i = 0; i < pa.size(); ++i) {
      CHECK(pa[i].x == pb[i].x);
      CHECK(pa[i].y == pb[i].y);
    }
  }
}

}  // namespace

TEST_CASE("The landmark model compiled at build time is the installed model, mapped",
          "[track][landmarks]") {
  const std::optional<ShapeModel> mapped =
      ShapeModel::MapCompiled(CompiledLandmarkModelPath(), kDefaultLandmarkModel);
  REQUIRE(mapped.has_value());
  const ShapeModel read = ShapeModel::Read(kDefaultLandmarkModel);
  CHECK(mapped->NumParts() == 68);
  CHECK(mapped->NumCascades() == 15);
  std::mt19937 rng(9);
  for (const PhotoFace& face : PhotoFaces()) {
    INFO(face.name);
    CheckSamePredictions(*mapped, read, face.gray, face.box, rng);
  }
}

TEST_CASE("A compiled model that is stale, damaged or missing is not used",
          "[track][landmarks][row17]") {
  std::mt19937 rng(21);
  const testing::TempDir dir;
  const std::string source = dir / "model.dat", compiled = dir / "model.rtsm";
  Write(source, SmallDlibModel(rng));
  const ShapeModel read = ShapeModel::Read(source);
  read.WriteCompiled(compiled, source);
  cv::Mat gray(120, 160, CV_8UC1);
  cv::randu(gray, 0, 256);
  cv::GaussianBlur(gray, gray, {0, 0}, 2.0);
  const cv::Rect box(30, 20, 90, 80);

  const std::optional<ShapeModel> mapped = ShapeModel::MapCompiled(compiled, source);
  REQUIRE(mapped.has_value());
  CheckSamePredictions(*mapped, read, gray, box, rng);
  CheckSamePredictions(ShapeModel::Load(source, compiled), read, gray, box, rng);

  SECTION("made from another version of the file") {
    namespace fs = std::filesystem;
    fs::last_write_time(source, fs::last_write_time(source) - std::chrono::seconds(5));
    CHECK_FALSE(ShapeModel::MapCompiled(compiled, source).has_value());
    CheckSamePredictions(ShapeModel::Load(source, compiled), read, gray, box, rng);
    std::ofstream(source, std::ios::app) << "x";
    CHECK_FALSE(ShapeModel::MapCompiled(compiled, source).has_value());
  }
  SECTION("missing") {
    CHECK_FALSE(ShapeModel::MapCompiled(dir / "none.rtsm", source).has_value());
    CHECK_FALSE(ShapeModel::MapCompiled(compiled, dir / "none.dat").has_value());
    CheckSamePredictions(ShapeModel::Load(source, dir / "none.rtsm"), read, gray, box, rng);
  }
  SECTION("damaged: cut short, or any byte of its header and tables changed") {
    std::ifstream in(compiled, std::ios::binary);
    const std::string good{std::istreambuf_iterator<char>(in), {}};
    for (const size_t cut : {size_t{0}, size_t{8}, size_t{100}, good.size() / 2, good.size() - 1}) {
      Write(compiled, good.substr(0, cut));
      CHECK_FALSE(ShapeModel::MapCompiled(compiled, source).has_value());
    }
    // Any change is either refused or yields a model whose every index is in range (the
    // sanitizer build would see a read outside it).
    std::uniform_int_distribution<size_t> at(0, 4095);
    std::uniform_int_distribution<int> byte(0, 255);
    int refused = 0;
    for (int k = 0; k < 300; ++k) {
      std::string bad = good;
      const size_t i = at(rng);
      bad[i] = char(k % 2 ? byte(rng) : bad[i] ^ 0x40);
      Write(compiled, bad);
      if (const auto m = ShapeModel::MapCompiled(compiled, source))
        (void)m->Predict(gray, box);
      else
        ++refused;
    }
    CHECK(refused > 0);
  }
}

TEST_CASE("The face detector serialized at build time finds what dlib's finds",
          "[track][landmarks]") {
  const LandmarkDetector68 ours;
  auto dlibs = dlib::get_frontal_face_detector();
  for (const std::string& name : testing::RealPhotos()) {
    INFO(name);
    const cv::Mat image = testing::LoadTestPhoto(name).image;
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    const int side = std::max(gray.cols, gray.rows);
    if (side > 800) cv::resize(gray, gray, {}, 800.0 / side, 800.0 / side, cv::INTER_AREA);
    auto want = dlibs(dlib::cv_image<unsigned char>(gray));
    std::vector<cv::Rect> got = ours.DetectFaces(gray, 800);
    REQUIRE(got.size() == want.size());
    std::sort(want.begin(), want.end(),
              [](const auto& a, const auto& b) { return a.area() > b.area(); });
    for (size_t i = 0; i < got.size(); ++i)
      CHECK(got[i] == cv::Rect(int(want[i].left()), int(want[i].top()), int(want[i].width()),
                               int(want[i].height())));
  }
}

}  // namespace retarget
