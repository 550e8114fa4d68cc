#define CATCH_CONFIG_RUNNER
#include "tests/testing/catch_runner.h"

#include <catch2/catch.hpp>

namespace retarget::testing {

int RunTestCases(char* program) {
  char* self[] = {program, nullptr};
  return Catch::Session().run(1, self);
}

}  // namespace retarget::testing
