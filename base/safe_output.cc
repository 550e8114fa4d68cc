#include "base/safe_output.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/error.h"

namespace retarget {
namespace fs = std::filesystem;
namespace {

// Temporary files a signal handler may have to remove: fixed storage, async-signal-safe.
constexpr int kSlots = 16;
constexpr size_t kPathMax = 4096;
std::array<char[kPathMax], kSlots> g_temp_paths{};
std::array<std::atomic<bool>, kSlots> g_temp_used{};

int RegisterTemp(const std::string& path) {
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (g_temp_used[i].compare_exchange_strong(expected, true)) {
      std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
      return i;
    }
  }
  return -1;
}

void UnregisterTemp(int slot) {
  if (slot >= 0) g_temp_used[slot] = false;
}

std::string Errno() { return std::strerror(errno); }

// Flushes a file (or, folder = true, a folder entry) to the disk. Folders that do not
// support fsync are accepted; a file that cannot be synced is an error (full disk, I/O).
void Fsync(const std::string& path, bool folder) {
  const int fd = ::open(path.c_str(), (folder ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) {
    if (folder) return;
    throw RunError(fmt::format("{}: cannot open to sync: {}", path, Errno()));
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && !(folder && (err == EINVAL || err == EROFS)))
    throw RunError(fmt::format("{}: fsync failed: {}", path, std::strerror(err)));
}

std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};

extern "C" void OnStopSignal(int) {
  g_stop.store(true);
  if (g_signals.fetch_add(1) >= 1) {
    for (int i = 0; i < kSlots; ++i)
      if (g_temp_used[i].load()) ::unlink(g_temp_paths[i]);
    ::_exit(1);
  }
}

// Whether `pid` is a running process (a zombie, killed but not yet reaped, is not).
bool ProcessAlive(pid_t pid) {
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  std::FILE* stat = std::fopen(fmt::format("/proc/{}/stat", pid).c_str(), "r");
  if (!stat) return true;
  char state = 0;
  const bool zombie = std::fscanf(stat, "%*d (%*[^)]) %c", &state) == 1 && state == 'Z';
  std::fclose(stat);
  return !zombie;
}

// Removes ".<stem>.retarget-tmp-<pid>-*" files in `folder` whose process is gone: what a
// run killed with SIGKILL (or a power cut) could not clean up. Files of live processes,
// including other runs writing to the same name, are left alone.
void RemoveStaleTemps(const fs::path& folder, const std::string& stem) {
  const std::string prefix = "." + stem + ".retarget-tmp-";
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    char* rest = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &rest, 10);
    if (pid <= 0 || *rest != '-' || pid == ::getpid()) continue;
    if (ProcessAlive(pid_t(pid))) continue;
    std::error_code remove_ec;
    fs::remove(it->path(), remove_ec);
  }
}

}  // namespace

void CheckDestination(const std::string& path, bool overwrite) {
  std::error_code ec;
  const fs::path final_fs(path);
  if (fs::is_directory(final_fs, ec))
    throw RunError(path + ": is a folder; give an output file name");
  if (!overwrite && fs::exists(final_fs, ec))
    throw RunError(path + ": already exists (use --overwrite to replace it)");
  fs::path folder = final_fs.parent_path();
  if (folder.empty()) folder = ".";
  if (!fs::is_directory(folder, ec))
    throw RunError(path + ": folder " + folder.string() +
                   (fs::exists(folder, ec) ? " is not a folder" : " does not exist"));
  if (::access(folder.c_str(), W_OK) != 0)
    throw RunError(fmt::format("{}: cannot write in {}: {}", path, folder.string(), Errno()));
}

SafeOutput::SafeOutput(std::string final_path, bool overwrite)
    : final_path_(std::move(final_path)), overwrite_(overwrite) {
  CheckDestination(final_path_, overwrite_);
  const fs::path final_fs(final_path_);
  fs::path folder = final_fs.parent_path();
  if (folder.empty()) folder = ".";
  RemoveStaleTemps(folder, final_fs.stem().string());
  static std::atomic<int> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path temp =
        folder / fmt::format(".{}.retarget-tmp-{}-{}{}", final_fs.stem().string(), ::getpid(),
                             counter++, final_fs.extension().string());
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::close(fd);
      temp_path_ = temp.string();
      slot_ = RegisterTemp(temp_path_);
      return;
    }
    if (errno != EEXIST)
      throw RunError(
          fmt::format("{}: cannot write in {}: {}", final_path_, folder.string(), Errno()));
  }
  throw RunError(final_path_ + ": cannot create a temporary file beside it");
}

SafeOutput::~SafeOutput() { Discard(); }

void SafeOutput::Discard() {
  if (done_) return;
  done_ = true;
  ::unlink(temp_path_.c_str());
  UnregisterTemp(slot_);
}

void SafeOutput::Commit() {
  if (done_) throw RunError(final_path_ + ": output already finished");
  Fsync(temp_path_, false);
  if (overwrite_) {
    if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
      throw RunError(fmt::format("{}: cannot rename the finished output into place: {}",
                                 final_path_, Errno()));
  } else {
    // link() fails if the final path exists meanwhile: never replace a file not ours.
    if (::link(temp_path_.c_str(), final_path_.c_str()) != 0) {
      if (errno == EEXIST)
        throw RunError(final_path_ + ": appeared while running (use --overwrite to replace it)");
      // File systems without hard links: check and rename.
      std::error_code ec;
      if (fs::exists(final_path_, ec))
        throw RunError(final_path_ + ": already exists (use --overwrite to replace it)");
      if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
        throw RunError(fmt::format("{}: cannot rename the finished output into place: {}",
                                   final_path_, Errno()));
    } else {
      ::unlink(temp_path_.c_str());
    }
  }
  done_ = true;
  UnregisterTemp(slot_);
  fs::path folder = fs::path(final_path_).parent_path();
  Fsync(folder.empty() ? "." : folder.string(), true);
}

SafeLineFile::SafeLineFile(const std::string& final_path, bool overwrite)
    : output_(final_path, overwrite) {
  file_ = std::fopen(output_.temp_path().c_str(), "w");
  if (!file_) throw RunError(fmt::format("{}: cannot be written: {}", final_path, Errno()));
}

SafeLineFile::~SafeLineFile() {
  if (file_) std::fclose(file_);
}

void SafeLineFile::WriteLine(std::string_view line) {
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() ||
      std::fputc('\n', file_) == EOF || std::fflush(file_) != 0)
    throw RunError(fmt::format("{}: writing failed: {}", output_.final_path(), Errno()));
}

void SafeLineFile::Commit() {
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) throw RunError(fmt::format("{}: writing failed: {}", output_.final_path(), Errno()));
  output_.Commit();
}

std::atomic<bool>& StopRequested() { return g_stop; }

const std::atomic<bool>& InstallStopSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // Past a file size limit (ulimit -f) writes then fail with EFBIG, reported and cleaned up
  // like a full disk, instead of the process being killed with its temporary file left.
  std::signal(SIGXFSZ, SIG_IGN);
  return g_stop;
}

}  // namespace retarget
