// The batch job lists (retarget batch): the same bytes read as CSV and as YAML, as a user's
// list may be either.
#include "app/batch.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  for (const char* name : {"jobs.csv", "jobs.yaml"}) {
    const std::string path = fuzz::WriteInput(data, size, name);
    fuzz::Expect([&] {
      const std::vector<BatchRow> rows = ReadBatchList(path);
      // Rows come numbered in order, each with an input and a rig.
      for (size_t i = 0; i < rows.size(); ++i)
        if (rows[i].index != static_cast<int>(i) || rows[i].input.empty() || rows[i].rig.empty())
          std::abort();
    });
  }
  return 0;
}
