#include <catch2/catch.hpp>

#include <fstream>

#include "base/error.h"
#include "base/safe_output.h"
#include "tests/testing/helpers.h"

namespace retarget {
using testing::TempDir;

namespace {
void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
std::string Read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST_CASE("A committed output appears whole under its name; nothing else is left",
          "[safe_output]") {
  TempDir dir;
  const std::string final_path = dir / "out.mp4";
  {
    SafeOutput out(final_path, false);
    CHECK(out.temp_path().find(".out.retarget-tmp-") != std::string::npos);
    CHECK(out.temp_path().size() > 4);
    CHECK(out.temp_path().substr(out.temp_path().size() - 4) == ".mp4");
    Write(out.temp_path(), "data");
    CHECK_FALSE(std::filesystem::exists(final_path));
    out.Commit();
  }
  CHECK(Read(final_path) == "data");
  CHECK(dir.List() == std::vector<std::string>{"out.mp4"});
}

TEST_CASE("An uncommitted output leaves nothing behind", "[safe_output]") {
  TempDir dir;
  {
    SafeOutput out(dir / "out.mp4", false);
    Write(out.temp_path(), "half");
  }
  CHECK(dir.List().empty());
}

TEST_CASE("An existing file is never replaced without overwrite", "[safe_output]") {
  TempDir dir;
  const std::string final_path = dir / "out.mp4";
  Write(final_path, "precious");
  CHECK_THROWS_WITH(SafeOutput(final_path, false),
                    final_path + ": already exists (use --overwrite to replace it)");
  {
    // Appearing while the run goes on is caught at commit.
    std::filesystem::remove(final_path);
    SafeOutput out(final_path, false);
    Write(out.temp_path(), "new");
    Write(final_path, "precious");
    CHECK_THROWS_AS(out.Commit(), RunError);
  }
  CHECK(Read(final_path) == "precious");
  CHECK(dir.List() == std::vector<std::string>{"out.mp4"});
  {
    SafeOutput out(final_path, true);
    Write(out.temp_path(), "new");
    out.Commit();
  }
  CHECK(Read(final_path) == "new");
}

TEST_CASE("A missing destination folder is refused", "[safe_output]") {
  TempDir dir;
  CHECK_THROWS_WITH(SafeOutput(dir / "no/such/out.mp4", false), Catch::Contains("does not exist"));
  CHECK_THROWS_WITH(SafeOutput(dir.path().string(), false), Catch::Contains("is a folder"));
}

}  // namespace retarget
