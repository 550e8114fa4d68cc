// The layers as the code runs, checked on the sources' includes: each layer uses only the
// layers below it, a stage folder's algorithms know nothing of the pipeline (only its
// *_stage adapter does), and no stage folder includes another but the rig they share. Prints the
// include edges between layers (scripts/layers).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace retarget {
namespace {
namespace fs = std::filesystem;

// Bottom first. A layer may include its own and those before it in its `uses`.
struct Layer {
  std::string name;
  std::set<std::string> uses;
};

const std::vector<Layer>& Layers() {
  static const std::vector<Layer> layers = {
      {"base", {"base"}},
      {"pipeline", {"base", "pipeline"}},
      {"media", {"base", "media"}},
      {"face", {"face"}},
      {"algorithms", {"base", "media", "face", "algorithms"}},
      {"stages", {"base", "pipeline", "media", "face", "algorithms", "stages"}},
      {"app", {"base", "pipeline", "media", "face", "algorithms", "stages", "app"}},
  };
  return layers;
}

// The layer of a project path ("stages/fit/fit_stage.h" -> "stages"), "" for none.
std::string LayerOf(const std::string& path) {
  const std::string top = path.substr(0, path.find('/'));
  if (top == "base" || top == "pipeline" || top == "media" || top == "face" || top == "app")
    return top;
  if (top != "stages") return "";
  const std::string file = fs::path(path).stem().string();
  const bool adapter = file.size() > 6 && file.compare(file.size() - 6, 6, "_stage") == 0;
  return adapter ? "stages" : "algorithms";
}

// "fit" for "stages/fit/fit_stage.h", "" outside stages/.
std::string StageFolderOf(const std::string& path) {
  if (path.rfind("stages/", 0) != 0) return "";
  const size_t end = path.find('/', 7);
  return end == std::string::npos ? "" : path.substr(7, end - 7);
}

struct Include {
  std::string from, to;  // project paths
};

std::vector<Include> ProjectIncludes(const fs::path& root) {
  static const std::regex include(R"re(^\s*#\s*include\s+"([^"]+)")re");
  std::vector<Include> out;
  for (const char* top : {"base", "pipeline", "media", "face", "stages", "app"})
    for (const auto& entry : fs::recursive_directory_iterator(root / top)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".h" && ext != ".cc") continue;
      std::ifstream in(entry.path());
      std::string line;
      while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_search(line, m, include))
          out.push_back({fs::relative(entry.path(), root).string(), m[1].str()});
      }
    }
  return out;
}

}  // namespace

TEST_CASE("Each layer includes only the layers below it", "[layers]") {
  const fs::path root = RETARGET_SOURCE_DIR;
  std::map<std::pair<std::string, std::string>, int> edges;
  std::vector<std::string> wrong;
  for (const Include& inc : ProjectIncludes(root)) {
    const std::string from = LayerOf(inc.from), to = LayerOf(inc.to);
    if (from.empty() || to.empty()) continue;  // generated headers (app/version.h) included
    ++edges[{from, to}];
    const auto layer = std::find_if(Layers().begin(), Layers().end(),
                                    [&](const Layer& l) { return l.name == from; });
    if (!layer->uses.count(to)) wrong.push_back(inc.from + " -> " + inc.to);
    // Between stage folders, only down to the rig they share: no stage knows another.
    const std::string from_stage = StageFolderOf(inc.from), to_stage = StageFolderOf(inc.to);
    if (!from_stage.empty() && !to_stage.empty() && from_stage != to_stage && to_stage != "rig")
      wrong.push_back(inc.from + " -> " + inc.to + " (another stage)");
  }
  std::ostringstream table;
  table << "include edges between layers (from -> to: count):\n";
  for (const auto& [edge, n] : edges)
    if (edge.first != edge.second)
      table << "  " << edge.first << " -> " << edge.second << ": " << n << "\n";
  std::string listed;
  for (const auto& w : wrong) listed += "\n  " + w;
  WARN(table.str());
  INFO("includes that go up or sideways:" << listed);
  CHECK(wrong.empty());
  CHECK(edges.size() > 8);  // the walk found the sources
}

}  // namespace retarget
