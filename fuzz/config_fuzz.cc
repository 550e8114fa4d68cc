// The stage configuration: a --config YAML file and --set overrides, as the command line
// loads them. Input lines that start with "--set " are overrides (in order); the others
// are the file. Whatever loads must dump to YAML that loads to the same dump.
#include <sstream>

#include "app/config.h"
#include "fuzz/fuzz_util.h"
#include "pipeline/config_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::string file;
  std::vector<std::string> sets;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("--set ", 0) == 0)
      sets.push_back(line.substr(6));
    else
      file += line + "\n";
  }
  const std::string path =
      fuzz::WriteInput(reinterpret_cast<const uint8_t*>(file.data()), file.size(), "config.yaml");
  return fuzz::Expect([&] {
    Config config = LoadConfig(path, sets);
    const std::string dump = ConfigLoader(config.Sections()).Dump();
    Config again;
    ConfigLoader loader(again.Sections());
    loader.LoadText(dump, "dump");
    loader.Check();
    if (ConfigLoader(again.Sections()).Dump() != dump) std::abort();
  });
}
