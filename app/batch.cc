#include "app/batch.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/job.h"
#include "app/video_commands.h"
#include "base/error.h"
#include "base/fingerprint.h"
#include "base/text.h"
#include "base/yaml_document.h"
#include "media/video_concat.h"

namespace retarget {
namespace fs = std::filesystem;

namespace {

constexpr const char* kJobTag = "retarget_job";

std::string Resolve(const fs::path& dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (dir / path).string();
}

// One CSV line's fields (double quotes around a field that holds commas).
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' && quoted && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"', ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  for (auto& f : fields) f = Trim(f);
  return fields;
}

std::vector<BatchRow> ReadCsv(const std::string& path, const fs::path& dir) {
  std::ifstream in(path);
  std::string line;
  std::vector<BatchRow> rows;
  int number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const std::vector<std::string> fields = CsvFields(line);
    if (!header) {
      if (fields.size() < 2 || fields[0] != "input" || fields[1] != "rig" ||
          (fields.size() > 2 && fields[2] != "output") || fields.size() > 3)
        throw ConfigError(
            fmt::format("{}: line {}: expected the header input,rig,output", path, number));
      header = true;
      continue;
    }
    if (fields.size() < 2 || fields.size() > 3 || fields[0].empty() || fields[1].empty())
      throw ConfigError(fmt::format("{}: line {}: expected input,rig[,output]", path, number));
    rows.push_back({static_cast<int>(rows.size()), Resolve(dir, fields[0]), Resolve(dir, fields[1]),
                    fields.size() > 2 ? Resolve(dir, fields[2]) : ""});
  }
  return rows;
}

std::vector<BatchRow> ReadYaml(const std::string& path, const fs::path& dir) {
  YamlReader reader(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    reader.Fail("", e.what());
  }
  reader.CheckKeys(root, "", {"jobs"});
  const YAML::Node jobs = root["jobs"];
  if (!jobs.IsSequence()) ThrowTypeError(jobs, path + ": jobs", "a list of {input, rig, output}");
  std::vector<BatchRow> rows;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const std::string at = fmt::format("jobs[{}]", i);
    reader.CheckKeys(jobs[i], at, {"input", "rig", "output"});
    BatchRow row;
    row.index = static_cast<int>(i);
    row.input = Resolve(dir, reader.Text(jobs[i]["input"], at + ".input"));
    row.rig = Resolve(dir, reader.Text(jobs[i]["rig"], at + ".rig"));
    if (jobs[i]["output"])
      row.output = Resolve(dir, reader.Text(jobs[i]["output"], at + ".output"));
    rows.push_back(row);
  }
  return rows;
}

// What the row's output must say it was made from.
std::string JobTag(const BatchRow& row, const Config& config) {
  return HashText(FileFingerprint(row.input) + "|" + FolderFingerprint(row.rig) + "|" +
                  ConfigYaml(config));
}

std::string OutputOf(const BatchRow& row) {
  return row.output.empty() ? DefaultOutputPath(row.input) : row.output;
}

// The tag of an existing output ("" when absent or unreadable); `exists` says whether it is
// there.
std::string TagOf(const std::string& output, bool* exists) {
  std::error_code ec;
  *exists = fs::exists(output, ec);
  if (!*exists) return "";
  try {
    return ProbeVideoPart(output, kJobTag).tag;
  } catch (const RunError&) {
    return "";
  }
}

struct RowResult {
  std::string status;  // done, skipped, failed, missing
  int64_t frames = 0;
  double seconds = 0;
  std::string detail;
};

RowResult RunRow(const BatchRow& row, const BatchRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  RowResult result;
  try {
    const std::string tag = JobTag(row, request.config);
    const std::string output = OutputOf(row);
    bool exists = false;
    const std::string found = TagOf(output, &exists);
    if (exists && found == tag)
      return {request.status_only ? "done" : "skipped", 0, 0, "complete already"};
    if (request.status_only) return {exists ? "stale" : "missing", 0, 0, ""};
    if (exists && found.empty() && !request.overwrite)
      throw RunError(output + ": exists and was not made by this batch (--overwrite redoes it)");
    RetargetRequest job;
    job.input = row.input;
    job.rig_folder = row.rig;
    job.output = output;
    job.overwrite = exists;  // this row's own stale output, or --overwrite
    job.quiet = true;
    job.config = request.config;
    job.tags = {{kJobTag, tag}};
    std::string written;
    const RunSummary summary = RunRetargetJob(job, &written);
    result = {"done", summary.frames, 0, ""};
  } catch (const std::exception& e) {
    if (StopRequested().load()) throw;  // Ctrl-C stops the batch, not only the row
    result = {"failed", 0, 0, e.what()};
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string RowLine(const BatchRow& row, const RowResult& r) {
  std::string line = fmt::format("row {}: {}", row.index, r.status);
  if (r.status == "done") line += fmt::format(", {} frames in {:.1f} s", r.frames, r.seconds);
  if (!r.detail.empty()) line += ": " + r.detail;
  return line + " -> " + OutputOf(row);
}

}  // namespace

std::vector<BatchRow> ReadBatchList(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ConfigError(path + ": no such job list");
  const fs::path dir = fs::path(path).parent_path();
  const std::string ext = fs::path(path).extension().string();
  std::vector<BatchRow> rows =
      ext == ".yaml" || ext == ".yml" ? ReadYaml(path, dir) : ReadCsv(path, dir);
  if (rows.empty()) throw ConfigError(path + ": no jobs in the list");
  return rows;
}

int RunBatch(const BatchRequest& request) {
  const std::vector<BatchRow> rows = ReadBatchList(request.list);
  if (request.row >= static_cast<int>(rows.size()))
    throw ConfigError(
        fmt::format("--row {}: {} has rows 0 to {}", request.row, request.list, rows.size() - 1));
  std::vector<std::pair<BatchRow, RowResult>> results;
  for (const BatchRow& row : rows) {
    if (request.row >= 0 && row.index != request.row) continue;
    results.emplace_back(row, RunRow(row, request));
    if (!request.quiet) fmt::print(stderr, "retarget: {}\n", RowLine(row, results.back().second));
  }
  bool all_done = true;
  for (const auto& [row, r] : results)
    all_done = all_done && (r.status == "done" || r.status == "skipped");
  if (!request.quiet && results.size() > 1) {
    fmt::print("{:>4}  {:<8}  {:>7}  {:>8}  {}\n", "row", "status", "frames", "seconds", "output");
    for (const auto& [row, r] : results)
      fmt::print("{:>4}  {:<8}  {:>7}  {:>8.1f}  {}\n", row.index, r.status, r.frames, r.seconds,
                 OutputOf(row));
  }
  return all_done ? 0 : 1;
}

}  // namespace retarget
