// Shared by the fuzz targets: the input as a file (most readers take a path), and the one
// rule of every target: a reader may refuse its input only with the project's own errors,
// which name the file and the reason. Anything else escaping (another exception, a crash, a
// sanitizer report) is a bug.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "base/error.h"

namespace retarget::fuzz {

// A scratch folder of this process, made once (and left for the OS's temp cleaning: a
// fuzzer stops by signal, not by returning).
inline const std::filesystem::path& ScratchDir() {
  // Never destroyed, so that the exit handler may still use it.
  static const auto* dir = [] {
    auto* d = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                        ("retarget-fuzz-" + std::to_string(::getpid())));
    std::filesystem::create_directories(*d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return *dir;
}

// Writes the input to `name` in the scratch folder; returns its path.
inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = (ScratchDir() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

// Runs `body`, accepting the project's errors.
template <typename Body>
int Expect(Body&& body) {
  try {
    body();
  } catch (const ConfigError&) {
  } catch (const RunError&) {
  }
  return 0;
}

}  // namespace retarget::fuzz
