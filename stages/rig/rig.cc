#include "stages/rig/rig.h"

#include <fmt/format.h>
#include <algorithm>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "base/error.h"
#include "base/text.h"
#include "base/yaml_document.h"
#include "media/image_file.h"
#include "media/image_io.h"
#include "stages/rig/pose_basis.h"

namespace retarget {
namespace fs = std::filesystem;

std::vector<int> Rig::PhotosOf(int expression) const {
  std::vector<int> out;
  for (size_t i = 0; i < photos.size(); ++i)
    if (photos[i].expression == expression) out.push_back(static_cast<int>(i));
  return out;
}

std::vector<int> FaceOutline(const Rig& rig) { return LayoutOf(rig).outline; }

FaceLayout LayoutOf(const Rig& rig) {
  return rig.scheme == PointScheme::kIbug68 ? Ibug68Layout() : GenericLayout(rig.n_points);
}

std::vector<int> DefaultRigidPoints(PointScheme scheme, int n_points) {
  if (scheme == PointScheme::kIbug68) return {27, 28, 29, 30, 31, 35, 36, 39, 42, 45};
  std::vector<int> all(n_points);
  for (int i = 0; i < n_points; ++i) all[i] = i;
  return all;
}

std::vector<double> CompleteWeights(const std::vector<std::pair<std::string, double>>& named,
                                    const std::vector<std::string>& expressions) {
  std::vector<double> weights(expressions.size(), 0.0);
  std::vector<bool> given(expressions.size(), false);
  for (const auto& [name, w] : named) {
    const auto it = std::find(expressions.begin(), expressions.end(), name);
    if (it == expressions.end())
      throw RunError("'" + name + "' is not an expression of the rig (" + Join(expressions, ", ") +
                     ")" + DidYouMean(name, expressions));
    weights[it - expressions.begin()] = w;
    given[it - expressions.begin()] = true;
  }
  double sum = 0;
  for (double w : weights) sum += w;
  if (std::abs(sum - 1.0) > 1e-6) {
    const auto free = std::find(given.begin(), given.end(), false);
    if (free == given.end())
      throw RunError(fmt::format("the weights sum to {:.3g}; they must sum to 1", sum));
    weights[free - given.begin()] = 1.0 - sum;
  }
  return weights;
}

namespace {

constexpr double kMaxImageMegapixels = 100;
// PoseBasis::conditioning() of an expression's photos: below kMinPoseConditioning
// (pose_basis.h) they are one pose, below this the basis is weak.
constexpr double kGoodPoseConditioning = 0.03;

cv::Mat ReadImage(const std::string& path, cv::Size* size, PhotoPixels pixels) {
  cv::Mat image = ReadImageFile(path);
  if (image.empty()) throw RunError("cannot be read as an image");
  if (double(image.total()) / 1e6 > kMaxImageMegapixels) throw RunError("the image is too large");
  *size = image.size();
  return pixels == PhotoPixels::kKept ? image : cv::Mat();
}

// A triangle file's mesh turned to the project's winding, each triangle on its own (files
// come in either, or mixed): a triangle without area on the photos' mean shape is an error,
// one folded in most photos a warning, both naming the file's line.
void OrientFileTriangles(const Points& mean, const std::string& file, const std::vector<int>& lines,
                         const YamlReader& y, Rig* rig) {
  std::vector<Points> photos;
  for (const auto& p : rig->photos) photos.push_back(p.points);
  const MeshOrientation o = OrientTriangles(mean, photos, &rig->triangles);
  auto where = [&](int j) {
    const Triangle& t = rig->triangles[j];
    return fmt::format("{}: line {} ({} {} {})", file, lines[j], t[0], t[1], t[2]);
  };
  if (!o.degenerate.empty())
    y.Fail("triangles",
           where(o.degenerate[0]) + ": degenerate (its points lie on a line in the photos)" +
               (o.degenerate.size() > 1 ? fmt::format(" (and {} more)", o.degenerate.size() - 1)
                                        : ""));
  for (const auto& [j, in] : o.folded) {
    std::vector<std::string> names;
    for (int i : in) names.push_back(rig->photos[i].file);
    rig->warnings.push_back(where(j) + ": folded (its points go round the other way) in " +
                            Join(names, ", ") + ", which give it no texture");
  }
}

}  // namespace

namespace {

void ReadScheme(const YamlReader& y, const YAML::Node& root, Rig& rig) {
  if (root["version"] && y.Int(root["version"], "version", 1, 1000) != 1)
    y.Fail(root["version"], "version", "only version 1 is known");
  if (root["scheme"]) {
    const std::string scheme = y.Text(root["scheme"], "scheme");
    if (scheme == "ibug68")
      rig.scheme = PointScheme::kIbug68;
    else if (scheme == "custom")
      rig.scheme = PointScheme::kCustom;
    else
      y.Fail(root["scheme"], "scheme",
             "'" + scheme + "' is not one of ibug68, custom" +
                 DidYouMean(scheme, {"ibug68", "custom"}));
  }
  if (root["points_origin"])
    rig.points_origin = static_cast<int>(y.Int(root["points_origin"], "points_origin", 0, 1));
}

void ReadExpressions(const YamlReader& y, const YAML::Node& root, Rig& rig) {
  const YAML::Node expressions = root["expressions"];
  if (!expressions || !expressions.IsSequence() || expressions.size() == 0)
    y.Fail("expressions", "expected a list of expression names, e.g. [neutral, smile]");
  for (size_t i = 0; i < expressions.size(); ++i) {
    const std::string name = y.Text(expressions[i], fmt::format("expressions[{}]", i));
    if (std::find(rig.expressions.begin(), rig.expressions.end(), name) != rig.expressions.end())
      y.Fail(fmt::format("expressions[{}]", i), "'" + name + "' is listed twice");
    rig.expressions.push_back(name);
  }
}

// A photo's points: its points file, or detected when it has none (ibug68 with a detector).
Points PhotoPoints(const YamlReader& y, const YAML::Node& entry, const std::string& key,
                   const RigPhoto& photo, const RigLoadOptions& options, const Rig& rig) {
  std::error_code ec;
  const std::string points_path = rig.folder + "/" + photo.points_file;
  if (fs::exists(points_path, ec)) {
    try {
      return ReadPts(points_path, rig.points_origin);
    } catch (const RunError& e) {
      y.Fail(key + ".points", e.what());
    }
  }
  if (entry["points"]) y.Fail(key + ".points", photo.points_file + ": no such file");
  if (rig.scheme != PointScheme::kIbug68)
    y.Fail(key, photo.points_file +
                    ": no such file (scheme custom needs a points file for every photo)");
  if (!options.detector)
    y.Fail(key, photo.points_file + ": no such file (run 'retarget rig landmarks " + rig.folder +
                    "' to detect the points)");
  const cv::Mat image = options.pixels == PhotoPixels::kKept
                            ? photo.image
                            : ReadImageFile(rig.folder + "/" + photo.file);
  try {
    return options.detector(image);
  } catch (const std::exception& e) {
    y.Fail(key + ".file", photo.file + ": no points file and " + e.what());
  }
}

RigPhoto ReadPhoto(const YamlReader& y, const YAML::Node& entry, const std::string& key,
                   const RigLoadOptions& options, const Rig& rig) {
  y.CheckKeys(entry, key, {"file", "expression", "points"});
  RigPhoto photo;
  photo.file = y.Text(entry["file"], key + ".file");
  const std::string expression = y.Text(entry["expression"], key + ".expression");
  const auto it = std::find(rig.expressions.begin(), rig.expressions.end(), expression);
  if (it == rig.expressions.end())
    y.Fail(key + ".expression", "'" + expression + "' is not in expressions (" +
                                    Join(rig.expressions, ", ") + ")" +
                                    DidYouMean(expression, rig.expressions));
  photo.expression = static_cast<int>(it - rig.expressions.begin());
  photo.points_file = entry["points"] ? y.Text(entry["points"], key + ".points")
                                      : fs::path(photo.file).stem().string() + ".pts";
  const std::string image_path = rig.folder + "/" + photo.file;
  std::error_code ec;
  if (!fs::is_regular_file(image_path, ec)) y.Fail(key + ".file", photo.file + ": no such file");
  try {
    photo.image = ReadImage(image_path, &photo.size, options.pixels);
  } catch (const RunError& e) {
    y.Fail(key + ".file", photo.file + ": " + e.what());
  }
  photo.points_detected = !fs::exists(rig.folder + "/" + photo.points_file, ec);
  photo.points = PhotoPoints(y, entry, key, photo, options, rig);
  return photo;
}

void ReadPhotos(const YamlReader& y, const YAML::Node& root, const RigLoadOptions& options,
                Rig& rig) {
  const YAML::Node images = root["images"];
  if (!images || !images.IsSequence() || images.size() < 1)
    y.Fail("images", "expected a list of photos: {file: ..., expression: ...}");
  // One photo fixes no 3-D shape; ibug68 takes the mean face's depth, a custom scheme has
  // none to take.
  if (images.size() < 2 && rig.scheme != PointScheme::kIbug68)
    y.Fail("images",
           "scheme custom needs two or more photos in distinct poses: one photo "
           "fixes no 3-D shape, and a custom markup has no mean face to take it from "
           "(scheme ibug68 starts from one photo)");
  if (images.size() > 1000) y.Fail("images", "more than 1000 photos");
  for (size_t i = 0; i < images.size(); ++i)
    rig.photos.push_back(ReadPhoto(y, images[i], fmt::format("images[{}]", i), options, rig));
}

// ibug68 photos may give their irises' centres as two points after the 68.
void TakeIrisPoints(Rig& rig) {
  if (rig.scheme != PointScheme::kIbug68) return;
  for (RigPhoto& p : rig.photos)
    if (p.points.size() == 70) {
      p.irises = {p.points[68], p.points[69]};
      p.points.resize(68);
    }
}

// Every photo has the scheme's points, all known and inside the image.
void CheckPoints(const YamlReader& y, Rig& rig) {
  TakeIrisPoints(rig);
  rig.n_points = static_cast<int>(rig.photos[0].points.size());
  if (rig.scheme == PointScheme::kIbug68 && rig.n_points != 68)
    y.Fail("images[0]", fmt::format("{} has {} points; scheme ibug68 has 68, or 70 with the "
                                    "irises' centres (use scheme: custom for other markups)",
                                    rig.photos[0].points_file, rig.n_points));
  if (rig.n_points < 8)
    y.Fail("images[0]", fmt::format("{} has {} points; a rig needs at least 8",
                                    rig.photos[0].points_file, rig.n_points));
  for (size_t i = 0; i < rig.photos.size(); ++i) {
    const RigPhoto& p = rig.photos[i];
    const std::string key = fmt::format("images[{}]", i);
    if (static_cast<int>(p.points.size()) != rig.n_points)
      y.Fail(key,
             fmt::format("{} has {} points, {} has {}: every photo needs the same points",
                         p.points_file, p.points.size(), rig.photos[0].points_file, rig.n_points));
    for (int k = 0; k < rig.n_points; ++k) {
      const cv::Point2d& q = p.points[k];
      if (!IsKnown(q))
        y.Fail(key, fmt::format("{}: point {} is unknown (-1 -1); rig photos need every point",
                                p.points_file, k));
      if (q.x < -0.5 || q.y < -0.5 || q.x > p.size.width - 0.5 || q.y > p.size.height - 0.5)
        y.Fail(key,
               fmt::format("{}: point {} ({:.1f}, {:.1f}) is outside the {}x{} image{}",
                           p.points_file, k, q.x, q.y, p.size.width, p.size.height,
                           rig.points_origin == 0 ? " (1-based file? set points_origin: 1)" : ""));
    }
  }
}

// Each expression's photos in distinct poses (the rank of their coordinates, paper 3.1).
void CheckExpressionPoses(const YamlReader& y, Rig& rig) {
  for (size_t e = 0; e < rig.expressions.size(); ++e) {
    const auto photos = rig.PhotosOf(static_cast<int>(e));
    const std::string& name = rig.expressions[e];
    if (photos.empty()) y.Fail("expressions", "'" + name + "' has no photo in images");
    if (rig.photos.size() == 1) {
      rig.notes.push_back(
          "one photo: the head turns by a mean face's depth, which holds to about 30 degrees "
          "(further, the far side shows skin the photo never saw: a photo at yaw +-30 helps), "
          "and every expression comes from the performer's motion, the mouth's inside drawn "
          "and the lids closed over the photo's eyes (a smiling photo, an open mouth help)");
      continue;
    }
    if (photos.size() == 1) {
      rig.warnings.push_back("expression '" + name +
                             "' has one photo: its other poses are derived from the rig's 3-D "
                             "shape (a second photo in another pose is better)");
      continue;
    }
    std::vector<Points> views;
    for (int i : photos) views.push_back(rig.photos[i].points);
    const double conditioning = PoseBasis(views).conditioning();
    if (conditioning < kMinPoseConditioning)
      y.Fail("expressions", fmt::format("'{}': its photos are all in one pose (they must show the "
                                        "head turned differently; spread {:.4f}, at least {})",
                                        name, conditioning, kMinPoseConditioning));
    if (conditioning < kGoodPoseConditioning)
      rig.warnings.push_back(fmt::format(
          "expression '{}': its poses are close together (spread {:.3f}); poses beyond them "
          "will be extrapolated and may look distorted",
          name, conditioning));
  }
}

void ReadRigidPoints(const YamlReader& y, const YAML::Node& root, Rig& rig) {
  if (root["rigid_points"]) {
    const YAML::Node list = root["rigid_points"];
    if (!list.IsSequence()) y.Fail("rigid_points", "expected a list of point indices");
    std::set<int> seen;
    for (size_t i = 0; i < list.size(); ++i) {
      const int k =
          static_cast<int>(y.Int(list[i], fmt::format("rigid_points[{}]", i), 0, rig.n_points - 1));
      if (!seen.insert(k).second) y.Fail(fmt::format("rigid_points[{}]", i), "listed twice");
      rig.rigid_points.push_back(k);
    }
  } else {
    rig.rigid_points = DefaultRigidPoints(rig.scheme, rig.n_points);
    if (rig.scheme == PointScheme::kCustom && rig.expressions.size() > 1)
      rig.warnings.push_back(
          "scheme custom without rigid_points: every point is taken as rigid, though the "
          "expressions move some of them, which misleads the head's angles and the fit; list "
          "the points that do not move (eye corners, nose) as rigid_points");
  }
  if (rig.rigid_points.size() < 4)
    y.Fail("rigid_points", "at least 4 points that do not move with expression are needed");
}

void ReadControlPoints(const YamlReader& y, const YAML::Node& root, Rig& rig) {
  if (const YAML::Node cp = root["control_points"]) {
    y.CheckKeys(cp, "control_points", {"indices", "xyz"});
    const YAML::Node idx = cp["indices"], xyz = cp["xyz"];
    if (!idx || !idx.IsSequence() || !xyz || !xyz.IsSequence())
      y.Fail("control_points", "expected indices: [...] and xyz: [[x, y, z], ...]");
    if (idx.size() != xyz.size())
      y.Fail("control_points",
             fmt::format("{} indices but {} xyz triples", idx.size(), xyz.size()));
    if (idx.size() < 4) y.Fail("control_points", "at least 4 control points are needed");
    ControlPoints control;
    for (size_t i = 0; i < idx.size(); ++i) {
      control.indices.push_back(static_cast<int>(
          y.Int(idx[i], fmt::format("control_points.indices[{}]", i), 0, rig.n_points - 1)));
      const std::string key = fmt::format("control_points.xyz[{}]", i);
      if (!xyz[i].IsSequence() || xyz[i].size() != 3) y.Fail(key, "expected [x, y, z]");
      control.xyz.emplace_back(y.Real(xyz[i][0], key), y.Real(xyz[i][1], key),
                               y.Real(xyz[i][2], key));
    }
    rig.control_points = control;
  }
}

// The mesh: automatic on the photos' mean shape, or a file's, turned to the project's winding.
void ReadTriangles(const YamlReader& y, const YAML::Node& root, Rig& rig) {
  Points mean = MeanShape([&] {
    std::vector<Points> all;
    for (const auto& p : rig.photos) all.push_back(p.points);
    return all;
  }());
  const std::string triangles =
      root["triangles"] ? y.Text(root["triangles"], "triangles") : std::string("auto");
  if (triangles == "auto") {
    rig.auto_triangles = true;
    const FaceLayout layout = LayoutOf(rig);
    if (layout.has_features())
      mean = WithMouthOpen(mean, LipPairs(layout), layout.outer_lip_centres[0],
                           layout.outer_lip_centres[1]);
    rig.triangles = AutoTriangles(mean, FaceOutline(rig));
    if (!layout.mouth_mesh.empty()) rig.triangles = WithMouthMesh(rig.triangles, layout, mean);
    if (rig.triangles.empty()) y.Fail("triangles", "the points do not make any triangle");
  } else {
    rig.auto_triangles = false;
    const std::string path = rig.folder + "/" + triangles;
    std::ifstream in(path);
    if (!in) y.Fail("triangles", triangles + ": no such file (or 'auto')");
    std::stringstream text;
    text << in.rdbuf();
    std::vector<int> lines;
    try {
      rig.triangles = ParseTriangles(text.str(), triangles, rig.n_points, &lines);
    } catch (const RunError& e) {
      y.Fail("triangles", e.what());
    }
    OrientFileTriangles(mean, triangles, lines, y, &rig);
  }
  // The automatic mesh is made on the mean shape: it is clean there, or the points are.
  const auto problems = CheckTriangles(mean, rig.triangles);
  if (!problems.empty())
    y.Fail("triangles",
           (rig.auto_triangles ? std::string("auto: ") : triangles + ": ") + problems[0] +
               (problems.size() > 1 ? fmt::format(" (and {} more)", problems.size() - 1) : ""));
}

}  // namespace

Rig LoadRig(const std::string& folder_arg, const RigLoadOptions& options) {
  std::error_code ec;
  std::string folder = folder_arg;
  while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
  if (!fs::exists(folder, ec)) throw ConfigError(folder + ": no such rig folder");
  if (!fs::is_directory(folder, ec))
    throw ConfigError(folder + ": a rig is a folder holding rig.yaml and the photos");
  Rig rig;
  rig.folder = folder;
  const YamlReader y(rig.yaml_path());
  if (!fs::exists(rig.yaml_path(), ec)) throw ConfigError(rig.yaml_path() + ": no such file");
  const YAML::Node root = LoadYamlFile(rig.yaml_path());
  if (!root.IsMap()) y.Fail("", "expected a mapping of keys (version, scheme, images, ...)");
  y.CheckKeys(root, "",
              {"version", "scheme", "points_origin", "triangles", "expressions", "images",
               "rigid_points", "control_points"});
  ReadScheme(y, root, rig);
  ReadExpressions(y, root, rig);
  ReadPhotos(y, root, options, rig);
  CheckPoints(y, rig);
  CheckExpressionPoses(y, rig);
  ReadRigidPoints(y, root, rig);
  ReadControlPoints(y, root, rig);
  ReadTriangles(y, root, rig);
  return rig;
}

int NeutralExpression(const Rig& rig) {
  const auto it = std::find(rig.expressions.begin(), rig.expressions.end(), "neutral");
  return it == rig.expressions.end() ? 0 : static_cast<int>(it - rig.expressions.begin());
}

std::vector<double> PointWeights(const Rig& rig, double jaw_weight) {
  std::vector<double> w(rig.n_points, 1.0);
  if (rig.scheme == PointScheme::kIbug68)
    for (int k = 0; k <= 16 && k < rig.n_points; ++k) w[k] = jaw_weight;
  return w;
}

}  // namespace retarget
