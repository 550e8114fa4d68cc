// For the command-line tools built on the test helpers (make_example, bench_fixtures): the
// helpers check with Catch, so a tool's work runs as its one test case, in a Catch session
// whose implementation is compiled once (catch_runner.cc), not in every tool.
#pragma once

namespace retarget::testing {

// Runs the program's test cases as `program` with no arguments; the exit code of the run.
int RunTestCases(char* program);

}  // namespace retarget::testing
