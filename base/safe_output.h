// An output file that appears only when complete.
//
// The data is written to a temporary file in the destination folder (same file system, so
// the final rename is atomic); Commit() fsyncs it, renames it over the final path (refusing
// to replace an existing file unless overwrite was asked for) and fsyncs the folder. A
// SafeOutput destroyed without Commit() removes its temporary file, so a failed run leaves
// nothing behind and never touches an existing file at the final path.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <string_view>

namespace retarget {

// RunError naming `path` when it cannot be an output: it is a folder, it exists and
// !overwrite ("already exists (use --overwrite to replace it)"), or its folder is missing,
// not a folder or not writable. For refusing early, before slow work (SafeOutput checks
// again when it opens).
void CheckDestination(const std::string& path, bool overwrite);

class SafeOutput {
 public:
  // Fails (RunError) if `final_path` exists and !overwrite, or its folder is not writable.
  SafeOutput(std::string final_path, bool overwrite);
  ~SafeOutput();
  SafeOutput(const SafeOutput&) = delete;
  SafeOutput& operator=(const SafeOutput&) = delete;

  const std::string& final_path() const { return final_path_; }
  // Where to write: ".<name>.retarget-tmp-<pid>-<n><ext>" beside the final path. The file
  // is created empty (mode 0644 less umask) by the constructor.
  const std::string& temp_path() const { return temp_path_; }

  void Commit();
  // Removes the temporary file now (also done by the destructor).
  void Discard();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool overwrite_;
  bool done_ = false;
  int slot_ = -1;  // in the signal handler's list of files to remove
};

// A text file of lines written through a SafeOutput, each line flushed as it is written
// (readers may follow it during the run). Write errors name the final path and the reason.
class SafeLineFile {
 public:
  SafeLineFile(const std::string& final_path, bool overwrite);
  ~SafeLineFile();
  void WriteLine(std::string_view line);
  void Commit();

 private:
  SafeOutput output_;
  std::FILE* file_ = nullptr;
};

// Stop signals. SIGINT and SIGTERM set the flag (the run stops between frames and cleans
// up); a second signal removes every live temporary output and exits at once.
const std::atomic<bool>& InstallStopSignals();
// The flag, for tests and for code that asks without installing handlers.
std::atomic<bool>& StopRequested();

}  // namespace retarget
