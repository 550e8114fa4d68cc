// The options <-> YAML binding and the configuration loader, on a test struct.
#include <catch2/catch.hpp>

#include "base/error.h"
#include "base/yaml_document.h"
#include "pipeline/config_loader.h"
#include "pipeline/options.h"

namespace retarget {
namespace {

enum class Policy { kHold, kPassthrough, kFail };

struct SampleOptions {
  int window_px = 21;
  double weight = 0.5;
  bool enabled = true;
  std::string name = "dlib";
  Policy on_lost = Policy::kHold;
  int low = 1, high = 10;

  void Validate() const {
    if (low > high) throw ConfigError("sample.low: must not exceed sample.high");
  }
};

const OptionTable<SampleOptions>& TableOf(const SampleOptions&) {
  static const auto t = OptionTable<SampleOptions>("sample")
                            .Int("window_px", &SampleOptions::window_px, 3, 99, "window")
                            .Real("weight", &SampleOptions::weight, 0.0, 1.0, "weight")
                            .Bool("enabled", &SampleOptions::enabled, "on or off")
                            .Text("name", &SampleOptions::name, "a name")
                            .Choice("on_lost", &SampleOptions::on_lost,
                                    {{"hold", Policy::kHold},
                                     {"passthrough", Policy::kPassthrough},
                                     {"fail", Policy::kFail}},
                                    "policy")
                            .Int("low", &SampleOptions::low, 0, 100, "low")
                            .Int("high", &SampleOptions::high, 0, 100, "high");
  return t;
}

struct OtherOptions {
  int threads = 0;
};

const OptionTable<OtherOptions>& TableOf(const OtherOptions&) {
  static const auto t =
      OptionTable<OtherOptions>("other").Int("threads", &OtherOptions::threads, 0, 8, "n");
  return t;
}

struct Fixture {
  SampleOptions sample;
  OtherOptions other;
  ConfigLoader loader{{BindSection(sample), BindSection(other)}};
};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Defaults are valid and load from YAML", "[options]") {
  Fixture f;
  REQUIRE_NOTHROW(f.loader.Check());
  f.loader.LoadText(
      "sample: {window_px: 31, weight: 0.25, enabled: false, name: x, on_lost: fail}\n"
      "other: {threads: 2}",
      "test.yaml");
  f.loader.Check();
  CHECK(f.sample.window_px == 31);
  CHECK(f.sample.weight == 0.25);
  CHECK_FALSE(f.sample.enabled);
  CHECK(f.sample.name == "x");
  CHECK(f.sample.on_lost == Policy::kFail);
  CHECK(f.other.threads == 2);
}

TEST_CASE("Unknown keys and sections are rejected with the key path and a suggestion",
          "[options]") {
  Fixture f;
  CHECK(ErrorOf([&] { f.loader.LoadText("sample:\n  windw_px: 3\n", "s.yaml"); }) ==
        "s.yaml: line 2, column 3: sample.windw_px: unknown key (did you mean 'window_px'?); "
        "known keys: window_px, weight, enabled, name, on_lost, low, high");
  CHECK(ErrorOf([&] { f.loader.LoadText("sampel: {}", "s.yaml"); }) ==
        "s.yaml: unknown section 'sampel' (did you mean 'sample'?); sections: sample, other");
  CHECK(ErrorOf([&] {
          f.loader.LoadText("[1, 2]", "s.yaml");
        }).find("expected a mapping of sections") != std::string::npos);
}

TEST_CASE("Wrong types are rejected naming the key and what was found", "[options]") {
  Fixture f;
  CHECK(ErrorOf([&] { f.loader.LoadText("sample: {window_px: abc}", "s.yaml"); }) ==
        "s.yaml: line 1, column 21: sample.window_px: expected an integer, got 'abc'");
  CHECK(ErrorOf([&] {
          f.loader.LoadText("sample: {window_px: 2.5}", "s.yaml");
        }).find("expected an integer, got '2.5'") != std::string::npos);
  CHECK(ErrorOf([&] {
          f.loader.LoadText("sample: {weight: [1]}", "s.yaml");
        }).find("sample.weight: expected a number, got a list") != std::string::npos);
  CHECK(ErrorOf([&] {
          f.loader.LoadText("sample: {weight: .nan}", "s.yaml");
        }).find("sample.weight: expected a number") != std::string::npos);
  CHECK(ErrorOf([&] {
          f.loader.LoadText("sample: {enabled: maybe}", "s.yaml");
        }).find("sample.enabled: expected true or false, got 'maybe'") != std::string::npos);
  CHECK(ErrorOf([&] { f.loader.LoadText("sample: {on_lost: holdd}", "s.yaml"); })
            .find("sample.on_lost: 'holdd' is not one of hold, passthrough, fail (did you mean "
                  "'hold'?)") != std::string::npos);
  CHECK(ErrorOf([&] {
          f.loader.LoadText("sample: {window_px: }", "s.yaml");
        }).find("expected an integer, got nothing") != std::string::npos);
}

TEST_CASE("Range rules and cross-field rules are checked", "[options]") {
  Fixture f;
  f.loader.LoadText("sample: {window_px: 100}", "s.yaml");
  CHECK(ErrorOf([&] { f.loader.Check(); }) == "sample.window_px: 100 is out of range [3, 99]");
  f.sample = {};
  f.loader.LoadText("sample: {weight: -0.1}", "s.yaml");
  CHECK(ErrorOf([&] { f.loader.Check(); }) == "sample.weight: -0.1 is out of range [0.0, 1.0]");
  f.sample = {};
  f.loader.LoadText("sample: {low: 5, high: 4}", "s.yaml");
  CHECK(ErrorOf([&] { f.loader.Check(); }) == "sample.low: must not exceed sample.high");
}

TEST_CASE("A --set override changes one key, is parsed as YAML and names itself in errors",
          "[options]") {
  Fixture f;
  f.loader.ApplySet("sample.window_px=15");
  f.loader.ApplySet("sample.on_lost=passthrough");
  f.loader.ApplySet("other.threads=+3");
  CHECK(f.sample.window_px == 15);
  CHECK(f.sample.on_lost == Policy::kPassthrough);
  CHECK(f.other.threads == 3);
  CHECK(ErrorOf([&] { f.loader.ApplySet("sample.window_px=x"); }) ==
        "--set sample.window_px=x: sample.window_px: expected an integer, got 'x'");
  CHECK(ErrorOf([&] {
          f.loader.ApplySet("sample.nope=1");
        }).rfind("--set sample.nope=1: sample.nope: unknown key", 0) == 0);
  CHECK(ErrorOf([&] {
          f.loader.ApplySet("oter.threads=1");
        }).find("unknown section 'oter' (did you mean 'other'?)") != std::string::npos);
  CHECK(ErrorOf([&] { f.loader.ApplySet("window_px=1"); }).find("expected section.key=value") !=
        std::string::npos);
  CHECK(ErrorOf([&] {
          f.loader.ApplySet("sample.window_px");
        }).find("expected section.key=value") != std::string::npos);
}

TEST_CASE("The dump round-trips: loading it gives the same options", "[options]") {
  Fixture f;
  f.sample.window_px = 33;
  f.sample.weight = 0.1;
  f.sample.on_lost = Policy::kFail;
  f.sample.name = "a b: c";
  f.other.threads = 7;
  const std::string dumped = f.loader.Dump();
  CHECK(dumped.find("  window_px: 33  ") != std::string::npos);
  CHECK(dumped.find("# policy (hold, passthrough, fail)") != std::string::npos);
  Fixture g;
  g.loader.LoadText(dumped, "dump");
  CHECK(g.sample.window_px == 33);
  CHECK(g.sample.weight == 0.1);
  CHECK(g.sample.on_lost == Policy::kFail);
  CHECK(g.sample.name == "a b: c");
  CHECK(g.other.threads == 7);
  CHECK(g.loader.Dump() == dumped);
}

TEST_CASE("YAML documents are bounded in size and depth", "[options][yaml]") {
  CHECK(ErrorOf([] { ParseYaml(std::string(100, '[') + std::string(100, ']'), "deep.yaml"); }) ==
        "deep.yaml: nested deeper than 64 levels");
  CHECK(ErrorOf([] { ParseYaml(std::string(5 << 20, 'a'), "big.yaml"); }).find("too large") !=
        std::string::npos);
  CHECK(ErrorOf([] { ParseYaml("a: [1, 2", "bad.yaml"); }).rfind("bad.yaml: line", 0) == 0);
  CHECK(ErrorOf([] { LoadYamlFile("/nonexistent/x.yaml"); }) ==
        "/nonexistent/x.yaml: no such file");
  CHECK_NOTHROW(ParseYaml("a: {b: [1, 2, {c: 'x # [[[['}]}  # [[[[", "ok.yaml"));
}

}  // namespace retarget
