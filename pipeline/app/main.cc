// retarget's entry point: runs the command line and turns an error into one line on stderr
// and the exit code of SPEC section 2 (0 success, 1 the run failed, 2 bad usage or
// configuration).
#include <fmt/format.h>

#include <cstdio>
#include <exception>

#include "pipeline/app/cli.h"
#include "pipeline/error.h"
#include "pipeline/logging.h"

int main(int argc, char** argv) {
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
