#include "base/install_paths.h"

#include <unistd.h>

#include <filesystem>
#include <system_error>

namespace retarget {

std::string ExecutableFolder() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? "" : exe.parent_path().string();
}

std::string DataFile(const std::string& relative, const std::string& built) {
  const std::string folder = ExecutableFolder();
  if (folder.empty()) return built;
  const std::filesystem::path installed =
      std::filesystem::path(folder).parent_path() / "share" / "retarget" / relative;
  std::error_code ec;
  return std::filesystem::is_regular_file(installed, ec) ? installed.string() : built;
}

}  // namespace retarget
