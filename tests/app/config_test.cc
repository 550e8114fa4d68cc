// The real stage configuration: config/default.yaml equals the code defaults (and the
// README's table shows them), the defaults are valid, and each section's rules reject bad
// values.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "app/config.h"
#include "base/error.h"

namespace retarget {

TEST_CASE("config/default.yaml lists every key with its default and a comment", "[config]") {
  std::ifstream in(std::string(RETARGET_SOURCE_DIR) + "/config/default.yaml");
  REQUIRE(in);
  std::stringstream text;
  text << in.rdbuf();
  INFO("regenerate with: build/retarget --print-config > config/default.yaml");
  CHECK(text.str() == DefaultConfigYaml());
  Config config;
  for (const auto& section : config.Sections())
    for (const auto& [key, comment] : section.keys) {
      INFO(section.name << "." << key);
      CHECK(comment.size() > 5);
      CHECK(text.str().find("  " + key + ": ") != std::string::npos);
    }
}

TEST_CASE("The README's configuration table lists every key with its default", "[config]") {
  std::ifstream in(std::string(RETARGET_SOURCE_DIR) + "/README.md");
  REQUIRE(in);
  std::stringstream readme;
  readme << in.rdbuf();
  // "  key: value  # comment" lines of the dump, under "section:" lines.
  std::istringstream dump(DefaultConfigYaml());
  std::string section;
  int keys = 0;
  for (std::string line; std::getline(dump, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] != ' ') {
      section = line.substr(0, line.find(':'));
      continue;
    }
    const size_t colon = line.find(':');
    const std::string key = line.substr(2, colon - 2);
    std::string value = line.substr(colon + 1, line.find('#') - colon - 1);
    value.erase(0, value.find_first_not_of(' '));
    value.erase(value.find_last_not_of(' ') + 1);
    const std::string row = "| `" + section + "." + key + "` | `" + value + "` |";
    INFO(row);
    CHECK(readme.str().find(row) != std::string::npos);
    ++keys;
  }
  CHECK(keys > 30);
}

TEST_CASE("The default configuration is valid and loads from default.yaml", "[config]") {
  CHECK_NOTHROW(LoadConfig("", {}));
  CHECK_NOTHROW(LoadConfig(std::string(RETARGET_SOURCE_DIR) + "/config/default.yaml", {}));
}

TEST_CASE("Every key rejects a value of the wrong shape, naming its path", "[config]") {
  Config config;
  for (const auto& section : config.Sections())
    for (const auto& [key, comment] : section.keys) {
      const std::string path = section.name + "." + key;
      INFO(path);
      try {
        LoadConfig("", {path + "=[1, 2]"});
        FAIL("accepted a list");
      } catch (const ConfigError& e) {
        CHECK(std::string(e.what()).find(path) != std::string::npos);
      }
    }
}

TEST_CASE("Stage rules reject out-of-range values", "[config]") {
  auto rejects = [](const std::string& set, const std::string& message) {
    INFO(set);
    try {
      LoadConfig("", {set});
      FAIL("accepted");
    } catch (const ConfigError& e) {
      CHECK(std::string(e.what()).find(message) != std::string::npos);
    }
  };
  rejects("encode.crf=52", "encode.crf: 52 is out of range [0, 51]");
  rejects("encode.crf=-1", "encode.crf: -1 is out of range");
  rejects("encode.preset=quick", "encode.preset: 'quick' is not one of");
  rejects("encode.codec=h265", "encode.codec: 'h265' is not one of libx264, ffv1");
  rejects("encode.audio=mp3", "encode.audio: 'mp3' is not one of copy, aac, none");
  rejects("encode.audio_bitrate_kbps=8", "out of range [32, 512]");
  rejects("decode.threads=-2", "decode.threads: -2 is out of range");
  rejects("decode.max_error_rate=1.5", "decode.max_error_rate: 1.5 is out of range");
  rejects("decode.max_megapixels=0", "decode.max_megapixels: 0.0 is out of range");
  rejects("run.queue_frames=0", "run.queue_frames: 0 is out of range [1, 64]");
  rejects("encode.crff=20", "encode.crff: unknown key (did you mean 'crf'?)");
  CHECK(LoadConfig("", {"encode.crf=20", "encode.preset=slow"}).encode.crf == 20);
}

}  // namespace retarget
