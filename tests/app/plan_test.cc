// The pure parts of segment plans (app/segments.h) and the shipped engine manifests.
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>

#include "app/segments.h"
#include "tests/testing/helpers.h"

namespace retarget {
namespace {

TrackedFace FaceAt(int64_t frame) {
  TrackedFace face;
  face.frame = frame;
  return face;
}

}  // namespace

TEST_CASE("Frames split into segments as even as whole frames allow", "[unit][plan]") {
  using Ranges = std::vector<std::pair<int64_t, int64_t>>;
  CHECK(SplitFrames(10, 3) == Ranges{{0, 3}, {3, 6}, {6, 10}});
  CHECK(SplitFrames(4, 4) == Ranges{{0, 1}, {1, 2}, {2, 3}, {3, 4}});
  CHECK(SplitFrames(2, 5) == Ranges{{0, 1}, {1, 2}});  // never an empty segment
  CHECK(SplitFrames(7, 1) == Ranges{{0, 7}});
}

TEST_CASE("A segment warms up further back where the face was lost", "[unit][plan]") {
  std::vector<TrackedFace> faces;
  for (int64_t f = 0; f < 100; ++f)
    if (f < 30 || f >= 70) faces.push_back(FaceAt(f));  // no face in 30..69
  CHECK(WarmUpFrames(faces, 90, 10) == 10);             // a face at 80: the plain warm-up
  CHECK(WarmUpFrames(faces, 5, 10) == 5);               // the clip's start
  // Frame 60 has no face: the whole run holds frame 29's there, so the warm-up starts 10
  // frames before it.
  CHECK(WarmUpFrames(faces, 70, 10) == 70 - 19);
  CHECK(WarmUpFrames({}, 50, 10) == 10);  // no face anywhere: nothing to hold
}

TEST_CASE("A segment's identity is checked against its plan, whatever its tag holds",
          "[unit][plan]") {
  SegmentPlan plan;
  plan.id = "plan-id";
  plan.input_fingerprint = "input";
  plan.rig_fingerprint = "rig";
  plan.segments.push_back({1, 10, 20, "part.mp4", 10, 19});
  const PlanSegment& segment = plan.segments[0];
  const auto problem = [&](const std::string& tag) {
    return SegmentIdentityProblem(plan, segment, tag);
  };
  CHECK(problem(R"({"plan": "plan-id", "index": 1, "input": "input", "rig": "rig"})").empty());
  CHECK(problem("") == "was not made by a plan's segment run");
  CHECK(problem("[1, 2]") == "was not made by a plan's segment run");
  CHECK(problem(R"({"plan": "plan-id", "index": 1, "input": "other", "rig": "rig"})") ==
        "was made from another input");
  CHECK(problem(R"({"plan": "plan-id", "index": 1, "input": "input", "rig": 7})") ==
        "was made from another rig");
  CHECK(problem(R"({"plan": "plan-id", "index": 2, "input": "input", "rig": "rig"})") ==
        "was made from another plan");
  // Keys of another type are a mismatch, not an exception out of join.
  CHECK(problem(R"({"plan": "plan-id", "index": "1", "input": "input", "rig": "rig"})") ==
        "was made from another plan");
  CHECK(problem(R"({"plan": null, "index": 1.5, "input": ["input"], "rig": "rig"})") ==
        "was made from another input");
}

TEST_CASE("The engine manifests are valid YAML and scripts, and run a segment by index",
          "[unit][plan][engines]") {
  const std::string engines = testing::SourceDir() + "/engines";
  const YAML::Node job = YAML::LoadFile(engines + "/kubernetes/segments-job.yaml");
  CHECK(job["apiVersion"].as<std::string>() == "batch/v1");
  CHECK(job["kind"].as<std::string>() == "Job");
  const YAML::Node spec = job["spec"];
  CHECK(spec["completionMode"].as<std::string>() == "Indexed");
  CHECK(spec["completions"].as<int>() >= spec["parallelism"].as<int>());
  const YAML::Node container = spec["template"]["spec"]["containers"][0];
  CHECK(spec["template"]["spec"]["restartPolicy"].as<std::string>() == "Never");
  std::vector<std::string> args;
  for (const auto& a : container["args"]) args.push_back(a.as<std::string>());
  CHECK(args == std::vector<std::string>{"-q", "--plan", "/data/plan.json", "--segment",
                                         "$(JOB_COMPLETION_INDEX)"});
  CHECK(container["volumeMounts"][0]["mountPath"].as<std::string>() == "/data");
  for (const char* script : {"/parallel.sh", "/slurm/segments.sbatch"}) {
    const auto r = testing::RunCommand({"bash", "-n", engines + script});
    INFO(script << ": " << r.err);
    CHECK(r.exit_code == 0);
  }
  // The array task's index picks the segment; without one the script says what it needs.
  const auto outside = testing::RunCommand({"env", "-u", "SLURM_ARRAY_TASK_ID", "bash",
                                            engines + "/slurm/segments.sbatch", "plan.json"});
  CHECK(outside.exit_code != 0);
  CHECK(outside.err.find("job array") != std::string::npos);
}

}  // namespace retarget
