#include "stages/track/track_io.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "base/error.h"
#include "base/json.h"
#include "base/text.h"

namespace retarget {
namespace fs = std::filesystem;
namespace {

constexpr size_t kMaxLine = 4 << 20;
constexpr int kMaxPoints = 100000;

double Number(const nlohmann::json& j, const std::string& where, const char* key) {
  if (!j.is_number()) throw RunError(fmt::format("{}: \"{}\" must be a number", where, key));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw RunError(fmt::format("{}: \"{}\" is not finite", where, key));
  return v;
}

// A file read line by line, one face ahead: ForFrame hands out the face of the asked frame
// and keeps a later one for later.
class SequentialReader : public TrackReader {
 public:
  explicit SequentialReader(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw RunError(path + ": cannot be read");
  }
  std::optional<TrackedFace> ForFrame(int64_t frame) override {
    while (!pending_ || pending_->frame < frame)
      if (!ReadNext()) return std::nullopt;
    if (pending_->frame != frame) return std::nullopt;
    TrackedFace face = std::move(*pending_);
    pending_.reset();
    return face;
  }
  std::optional<TrackedFace> Next() override {
    if (!pending_ && !ReadNext()) return std::nullopt;
    TrackedFace face = std::move(*pending_);
    pending_.reset();
    return face;
  }

 protected:
  // Reads the next face into pending_; false at the end of the file.
  virtual bool ReadNext() = 0;
  // The next line that is not blank; false at the end. Counts lines, refuses long ones.
  bool NextLine(std::string* line) {
    while (std::getline(in_, *line)) {
      ++line_no_;
      if (line->size() > kMaxLine)
        throw RunError(fmt::format("{}: line {}: too long", path_, line_no_));
      if (line->find_first_not_of(" \t\r") != std::string::npos) return true;
    }
    return false;
  }

  std::string path_;
  std::ifstream in_;
  int line_no_ = 0;
  int64_t last_frame_ = -1;
  std::optional<TrackedFace> pending_;
};

class JsonLinesReader : public SequentialReader {
 public:
  explicit JsonLinesReader(const std::string& path) : SequentialReader(path) {}
  int points() const override { return points_; }

 private:
  bool ReadNext() override {
    std::string line;
    while (NextLine(&line)) {
      TrackedFace face = ParseTrackLine(line, fmt::format("{}: line {}", path_, line_no_));
      if (face.frame <= last_frame_)
        throw RunError(fmt::format("{}: line {}: frame {} after frame {}: frames must increase",
                                   path_, line_no_, face.frame, last_frame_));
      if (points_ == 0) points_ = static_cast<int>(face.points.size());
      if (static_cast<int>(face.points.size()) != points_)
        throw RunError(fmt::format("{}: line {}: {} points where earlier lines have {}", path_,
                                   line_no_, face.points.size(), points_));
      last_frame_ = face.frame;
      pending_ = std::move(face);
      return true;
    }
    return false;
  }

  int points_ = 0;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::stringstream in(line);
  while (std::getline(in, field, ',')) {
    const size_t b = field.find_first_not_of(" \t\r");
    const size_t e = field.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : field.substr(b, e - b + 1));
  }
  return out;
}

class OpenFaceReader : public SequentialReader {
 public:
  explicit OpenFaceReader(const std::string& path) : SequentialReader(path) {
    std::string header;
    if (!std::getline(in_, header)) throw RunError(path + ": empty file");
    line_no_ = 1;
    const auto names = SplitCsv(header);
    auto column = [&](const std::string& name, bool required) {
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) {
        if (required)
          throw RunError(path + ": no '" + name +
                         "' column (an OpenFace FeatureExtraction CSV has "
                         "frame, success, confidence, x_0..x_67, y_0..y_67)");
        return -1;
      }
      return static_cast<int>(it - names.begin());
    };
    frame_col_ = column("frame", true);
    success_col_ = column("success", false);
    confidence_col_ = column("confidence", false);
    for (int k = 0;; ++k) {
      const int x = column("x_" + std::to_string(k), false);
      const int y = column("y_" + std::to_string(k), false);
      if (x < 0 || y < 0) break;
      x_cols_.push_back(x), y_cols_.push_back(y);
    }
    if (x_cols_.size() < 4) throw RunError(path + ": no x_0.., y_0.. landmark columns");
    columns_ = names.size();
  }
  int points() const override { return static_cast<int>(x_cols_.size()); }

 private:
  double Field(const std::vector<std::string>& f, int col, const char* name) {
    double v = 0;
    const std::string& s = f[col];
    char* end = nullptr;
    v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(v))
      throw RunError(fmt::format("{}: line {}: {} '{}' is not a number", path_, line_no_, name, s));
    return v;
  }
  bool ReadNext() override {
    std::string line;
    while (NextLine(&line)) {
      const auto f = SplitCsv(line);
      if (f.size() != columns_)
        throw RunError(fmt::format("{}: line {}: {} fields where the header has {}", path_,
                                   line_no_, f.size(), columns_));
      const double frame = Field(f, frame_col_, "frame");
      if (frame != std::floor(frame) || frame < 1)
        throw RunError(
            fmt::format("{}: line {}: frame must be a whole number from 1", path_, line_no_));
      TrackedFace face;
      face.frame = static_cast<int64_t>(frame) - 1;  // OpenFace counts from 1
      if (face.frame <= last_frame_)
        throw RunError(fmt::format("{}: line {}: frames must increase", path_, line_no_));
      last_frame_ = face.frame;
      if (success_col_ >= 0 && Field(f, success_col_, "success") == 0) continue;  // no face
      if (confidence_col_ >= 0) face.confidence = Field(f, confidence_col_, "confidence");
      for (size_t k = 0; k < x_cols_.size(); ++k)
        face.points.emplace_back(Field(f, x_cols_[k], "x"), Field(f, y_cols_[k], "y"));
      pending_ = std::move(face);
      return true;
    }
    return false;
  }

  int frame_col_ = -1, success_col_ = -1, confidence_col_ = -1;
  std::vector<int> x_cols_, y_cols_;
  size_t columns_ = 0;
};

class PtsDirReader : public TrackReader {
 public:
  PtsDirReader(const std::string& path, int origin) : path_(path), origin_(origin) {
    bool any = false;
    for (const auto& e : fs::directory_iterator(path)) any |= e.path().extension() == ".pts";
    if (!any) throw RunError(path + ": no .pts files in this folder");
  }
  std::optional<TrackedFace> ForFrame(int64_t frame) override {
    const fs::path file = fs::path(path_) / fmt::format("{:06}.pts", frame + 1);
    std::error_code ec;
    if (!fs::exists(file, ec)) return std::nullopt;
    TrackedFace face;
    face.frame = frame;
    face.points = ReadPts(file.string(), origin_);
    if (points_ == 0) points_ = static_cast<int>(face.points.size());
    if (static_cast<int>(face.points.size()) != points_)
      throw RunError(fmt::format("{}: {} points where earlier files have {}", file.string(),
                                 face.points.size(), points_));
    return face;
  }
  std::optional<TrackedFace> Next() override {
    if (frames_.empty() && next_ == 0) {  // the files' frames, in order
      for (const auto& e : fs::directory_iterator(path_)) {
        const std::string stem = e.path().stem().string();
        if (e.path().extension() == ".pts" && !stem.empty() &&
            stem.find_first_not_of("0123456789") == std::string::npos && stem.size() < 12 &&
            std::stoll(stem) > 0)
          frames_.push_back(std::stoll(stem) - 1);
      }
      std::sort(frames_.begin(), frames_.end());
    }
    if (next_ >= frames_.size()) return std::nullopt;
    return ForFrame(frames_[next_++]);
  }
  int points() const override { return points_; }

 private:
  std::string path_;
  int origin_;
  int points_ = 0;
  std::vector<int64_t> frames_;
  size_t next_ = 0;
};

class MemoryReader : public TrackReader {
 public:
  MemoryReader(std::vector<TrackedFace> faces, std::string source)
      : faces_(std::move(faces)), source_(std::move(source)) {}
  std::optional<TrackedFace> ForFrame(int64_t frame) override {
    while (next_ < faces_.size() && faces_[next_].frame < frame) ++next_;
    // Each face is handed out once: moved, not copied.
    if (next_ < faces_.size() && faces_[next_].frame == frame) return std::move(faces_[next_++]);
    return std::nullopt;
  }
  std::optional<TrackedFace> Next() override {
    if (next_ >= faces_.size()) return std::nullopt;
    return std::move(faces_[next_++]);
  }
  int points() const override {
    return faces_.empty() ? 0 : static_cast<int>(faces_.front().points.size());
  }
  std::string source() const override { return source_; }

 private:
  std::vector<TrackedFace> faces_;
  std::string source_;
  size_t next_ = 0;
};

}  // namespace

std::unique_ptr<TrackReader> TrackInMemory(std::vector<TrackedFace> faces, std::string source) {
  return std::make_unique<MemoryReader>(std::move(faces), std::move(source));
}

namespace {

// "point_confidence" (one 0..1 a point) and "hidden" (point indices), each optional.
PointTrust ParseTrust(const nlohmann::json& j, size_t n_points, const std::string& where) {
  PointTrust trust;
  if (!j.contains("point_confidence") && !j.contains("hidden")) return trust;
  trust.confidence.assign(n_points, 1.f);
  trust.hidden.assign(n_points, false);
  if (j.contains("point_confidence")) {
    const auto& c = j["point_confidence"];
    if (!c.is_array() || c.size() != n_points)
      throw RunError(where + ": \"point_confidence\" must be a list of one number a point");
    for (size_t k = 0; k < n_points; ++k) {
      const double v = Number(c[k], where, "point_confidence");
      if (!(v >= 0 && v <= 1)) throw RunError(where + ": \"point_confidence\" lies in 0..1");
      trust.confidence[k] = float(v);
    }
  }
  if (j.contains("hidden")) {
    const auto& h = j["hidden"];
    if (!h.is_array() || h.size() > n_points)
      throw RunError(where + ": \"hidden\" must be a list of point indices");
    for (const auto& index : h) {
      const double k = Number(index, where, "hidden");
      if (k != std::floor(k) || k < 0 || k >= double(n_points))
        throw RunError(where + ": \"hidden\" must be a list of point indices from 0");
      trust.hidden[size_t(k)] = true;
    }
  }
  return trust;
}

// "irises": [[x, y, radius, confidence] or null, ...], one an eye, optional.
std::array<Iris, 2> ParseIrises(const nlohmann::json& j, const std::string& where) {
  std::array<Iris, 2> irises;
  if (!j.contains("irises")) return irises;
  const auto& list = j["irises"];
  const char* form = ": \"irises\" must be two of [x, y, radius, confidence] or null";
  if (!list.is_array() || list.size() != 2) throw RunError(where + form);
  for (size_t e = 0; e < 2; ++e) {
    const auto& v = list[e];
    if (v.is_null()) continue;
    if (!v.is_array() || v.size() != 4) throw RunError(where + form);
    Iris& iris = irises[e];
    iris.centre = {Number(v[0], where, "irises"), Number(v[1], where, "irises")};
    iris.radius = Number(v[2], where, "irises");
    iris.confidence = Number(v[3], where, "irises");
    if (!(iris.radius >= 0) || !(iris.confidence >= 0 && iris.confidence <= 1))
      throw RunError(where + ": an iris's radius is 0 or more, its confidence in 0..1");
  }
  return irises;
}

}  // namespace

TrackedFace ParseTrackLine(const std::string& line, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    throw RunError(where + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object())
    throw RunError(where + ": expected an object {\"frame\": ..., \"points\": ...}");
  TrackedFace face;
  if (!j.contains("frame")) throw RunError(where + ": no \"frame\"");
  const double frame = Number(j["frame"], where, "frame");
  if (frame != std::floor(frame) || frame < 0 || frame > 1e12)
    throw RunError(where + ": \"frame\" must be a whole number from 0");
  face.frame = static_cast<int64_t>(frame);
  if (!j.contains("points") || !j["points"].is_array())
    throw RunError(where + ": \"points\" must be a list of [x, y]");
  if (j["points"].size() > kMaxPoints) throw RunError(where + ": too many points");
  for (const auto& p : j["points"]) {
    if (p.is_null()) {
      face.points.emplace_back(NAN, NAN);
      continue;
    }
    if (!p.is_array() || p.size() != 2)
      throw RunError(where + ": each point must be [x, y] (or null, or [-1, -1] when unknown)");
    const double x = Number(p[0], where, "points"), y = Number(p[1], where, "points");
    face.points.emplace_back(x == -1 && y == -1 ? NAN : x, x == -1 && y == -1 ? NAN : y);
  }
  if (j.contains("confidence")) face.confidence = Number(j["confidence"], where, "confidence");
  face.trust = ParseTrust(j, face.points.size(), where);
  face.irises = ParseIrises(j, where);
  if (j.contains("yaw") && j.contains("pitch") && j.contains("roll"))
    face.angles = HeadAngles{Number(j["yaw"], where, "yaw"), Number(j["pitch"], where, "pitch"),
                             Number(j["roll"], where, "roll")};
  return face;
}

std::string FormatTrackLine(const TrackedFace& face) {
  Json points = Json::array();
  for (const auto& p : face.points)
    points.push_back(IsKnown(p) ? Json{Rounded(p.x, 2), Rounded(p.y, 2)} : Json{-1, -1});
  Json line = {
      {"frame", face.frame}, {"points", points}, {"confidence", Rounded(face.confidence, 3)}};
  if (!face.trust.empty()) {
    Json confidence = Json::array(), hidden = Json::array();
    for (size_t k = 0; k < face.trust.confidence.size(); ++k) {
      confidence.push_back(Rounded(face.trust.confidence[k], 2));
      if (face.trust.IsHidden(k)) hidden.push_back(k);
    }
    line["point_confidence"] = confidence;
    line["hidden"] = hidden;
  }
  if (face.irises[0].found() || face.irises[1].found()) {
    Json irises = Json::array();
    for (const Iris& iris : face.irises)
      irises.push_back(iris.found() ? Json{Rounded(iris.centre.x, 2), Rounded(iris.centre.y, 2),
                                           Rounded(iris.radius, 2), Rounded(iris.confidence, 2)}
                                    : Json(nullptr));
    line["irises"] = irises;
  }
  if (face.angles) {
    line["yaw"] = Rounded(face.angles->yaw_deg, 2);
    line["pitch"] = Rounded(face.angles->pitch_deg, 2);
    line["roll"] = Rounded(face.angles->roll_deg, 2);
  }
  return Line(line);
}

std::unique_ptr<TrackReader> OpenTrack(const std::string& path, int points_origin) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw RunError(path + ": no such file or folder");
  if (fs::is_directory(path, ec)) return std::make_unique<PtsDirReader>(path, points_origin);
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".csv") return std::make_unique<OpenFaceReader>(path);
  if (ext == ".jsonl" || ext == ".json" || ext == ".ndjson")
    return std::make_unique<JsonLinesReader>(path);
  throw RunError(path +
                 ": a track file is .jsonl (JSON lines) or .csv (OpenFace), or a folder of .pts");
}

}  // namespace retarget
