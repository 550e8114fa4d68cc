// Where things are: kept apart from helpers.cc (which needs Catch) so that benchmarks can
// use them.
#include <filesystem>

#include "tests/testing/helpers.h"

namespace retarget::testing {

std::string RetargetBinary() { return RETARGET_BINARY; }
std::string SourceDir() { return RETARGET_SOURCE_DIR; }
std::string SharedDir() {
  return (std::filesystem::path(RETARGET_SOURCE_DIR) / ".." / "shared").string();
}

}  // namespace retarget::testing
