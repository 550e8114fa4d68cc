#include "base/fingerprint.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include "base/error.h"

namespace retarget {
namespace fs = std::filesystem;

uint64_t HashBytes(const char* data, size_t size, uint64_t seed) {
  uint64_t h = seed;
  for (size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

std::string HashText(const std::string& text) {
  return fmt::format("{:016x}", HashBytes(text.data(), text.size()));
}

namespace {

// `size` bytes of `file` from `offset` hashed onto `h`.
uint64_t HashChunk(std::ifstream& file, uint64_t offset, uint64_t size, uint64_t h) {
  std::vector<char> buffer(size);
  file.seekg(static_cast<std::streamoff>(offset));
  file.read(buffer.data(), static_cast<std::streamsize>(size));
  return HashBytes(buffer.data(), static_cast<size_t>(file.gcount()), h);
}

}  // namespace

std::string FileFingerprint(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw RunError(path + ": no such file");
  const uint64_t size = fs::file_size(path, ec);
  std::ifstream file(path, std::ios::binary);
  if (ec || !file) throw RunError(path + ": cannot be read");
  constexpr uint64_t kChunk = 1 << 20;
  uint64_t h = HashChunk(file, 0, std::min(size, kChunk), HashBytes(nullptr, 0));
  if (size > kChunk) {
    file.clear();
    h = HashChunk(file, size / 2, std::min(kChunk, size - size / 2), h);
    file.clear();
    h = HashChunk(file, size - std::min(size, kChunk), std::min(size, kChunk), h);
  }
  return fmt::format("{}:{:016x}", size, h);
}

std::string FolderFingerprint(const std::string& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw RunError(folder + ": no such folder");
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file()) files.push_back(it->path());
  if (ec) throw RunError(folder + ": cannot be read");
  std::sort(files.begin(), files.end());
  uint64_t h = HashBytes(nullptr, 0);
  for (const fs::path& file : files) {
    const std::string name = fs::relative(file, folder).string();
    h = HashBytes(name.data(), name.size() + 1, h);  // with its terminating zero
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    h = HashBytes(bytes.data(), bytes.size(), h);
  }
  return fmt::format("{}:{:016x}", files.size(), h);
}

}  // namespace retarget
