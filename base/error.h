// Errors that end a run. main() catches them once, prints one line and returns the exit code.
//
// ConfigError: bad usage or configuration (exit 2). The message names the option, key path
//   or file and the rule it breaks, e.g. "encode.crf: 99 is out of range [0, 51]".
// RunError: the run failed (exit 1). The message says what was being done to what and why,
//   e.g. "ref.mp4: truncated or unfinished file (moov atom not found)".
// Interrupted: a SIGINT/SIGTERM stopped the run (exit 1).
#pragma once

#include <stdexcept>
#include <string>

namespace retarget {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Interrupted : public RunError {
 public:
  using RunError::RunError;
};

}  // namespace retarget
