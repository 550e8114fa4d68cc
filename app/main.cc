// retarget's entry point: runs the command line and turns an error into one line on stderr
// and the exit code of docs/command-line.md (0 success, 1 the run failed, 2 bad usage or
// configuration).
#include <fmt/format.h>
#include <malloc.h>

#include <cstdio>
#include <exception>

#include "app/cli.h"
#include "base/error.h"
#include "pipeline/logging.h"

namespace {
// The job frees and allocates frame-sized buffers (1-8 MB) on every frame and thread. glibc
// would give them to mmap and back to the kernel each time (and trim its heaps), and each
// such round costs page faults and TLB shoot-downs on every core. Kept in the heap, freed
// memory is reused, so memory stays flat in clip length.
void KeepBuffersInTheHeap() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}
}  // namespace

int main(int argc, char** argv) {
  KeepBuffersInTheHeap();
  auto fail = [](const char* what, int code) {
    retarget::status_line::Clear();
    fmt::print(stderr, "retarget: error: {}\n", what);
    return code;
  };
  try {
    return retarget::RunCommandLine(argc, argv);
  } catch (const retarget::ConfigError& e) {
    return fail(e.what(), 2);
  } catch (const retarget::Interrupted&) {
    return fail("interrupted; no output was written", 1);
  } catch (const std::exception& e) {
    return fail(e.what(), 1);
  }
}
