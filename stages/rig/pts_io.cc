#include "stages/rig/pts_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/error.h"
#include "base/safe_output.h"
#include "base/text.h"

namespace retarget {
namespace {

constexpr int kMaxPoints = 100000;
constexpr size_t kMaxBytes = 8 << 20;

bool ParseNumber(const std::string& s, double* out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(*out);
}

}  // namespace

Points ParsePts(const std::string& text, const std::string& name, int origin) {
  if (text.size() > kMaxBytes) throw RunError(name + ": too large for a points file");
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  long expected = -1;
  bool in_block = false, closed = false;
  Points points;
  auto fail = [&](const std::string& why) -> void {
    throw RunError(fmt::format("{}: line {}: {}", name, line_no, why));
  };
  while (std::getline(in, line)) {
    ++line_no;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    if (closed) fail("text after the closing '}'");
    if (!in_block) {
      if (line.rfind("version:", 0) == 0) continue;
      if (line.rfind("n_points:", 0) == 0) {
        double n = 0;
        if (!ParseNumber(Trim(line.substr(9)), &n) || n != std::floor(n) || n < 1 || n > kMaxPoints)
          fail("n_points must be a whole number from 1 to " + std::to_string(kMaxPoints));
        expected = static_cast<long>(n);
        continue;
      }
      if (line == "{") {
        if (expected < 0) fail("'{' before n_points");
        in_block = true;
        continue;
      }
      fail("expected 'version:', 'n_points:' or '{', got '" + line + "'");
    }
    if (line == "}") {
      closed = true;
      continue;
    }
    std::istringstream fields(line);
    std::string xs, ys, extra;
    fields >> xs >> ys;
    double x = 0, y = 0;
    if (!ParseNumber(xs, &x) || !ParseNumber(ys, &y) || (fields >> extra))
      fail("expected two numbers 'x y', got '" + line + "'");
    if (static_cast<long>(points.size()) >= expected)
      fail(fmt::format("more points than n_points = {}", expected));
    if (x == -1 && y == -1)
      points.emplace_back(NAN, NAN);
    else
      points.emplace_back(x - origin, y - origin);
  }
  if (expected < 0) throw RunError(name + ": not a .pts file (no n_points)");
  if (!in_block) throw RunError(name + ": no '{' block of points");
  if (!closed) throw RunError(name + ": the block of points is not closed with '}'");
  if (static_cast<long>(points.size()) != expected)
    throw RunError(
        fmt::format("{}: n_points is {} but {} points are listed", name, expected, points.size()));
  return points;
}

Points ReadPts(const std::string& path, int origin) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw RunError(path + ": no such file");
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxBytes) throw RunError(path + ": too large for a points file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunError(path + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return ParsePts(s.str(), path, origin);
}

std::string FormatPts(const Points& points, int origin) {
  std::string out = fmt::format("version: 1\nn_points: {}\n{{\n", points.size());
  for (const auto& p : points) {
    if (IsKnown(p))
      out += fmt::format("{:.3f} {:.3f}\n", p.x + origin, p.y + origin);
    else
      out += "-1 -1\n";
  }
  return out + "}\n";
}

void WritePts(const std::string& path, const Points& points, int origin) {
  SafeOutput output(path, true);
  std::ofstream out(output.temp_path(), std::ios::binary | std::ios::trunc);
  out << FormatPts(points, origin);
  out.close();
  if (!out) throw RunError(path + ": cannot be written");
  output.Commit();
}

}  // namespace retarget
