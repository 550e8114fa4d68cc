// The real stage configuration: config/default.yaml equals the code defaults, the defaults
// are valid, and each section's rules reject bad values.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "pipeline/app/config.h"
#include "pipeline/error.h"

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
