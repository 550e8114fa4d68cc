// The runner with test stages: order, contracts, failure propagation, cancellation and
// bounded buffering, threaded and on one thread.
#include <catch2/catch.hpp>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>

#include "base/error.h"
#include "pipeline/runner.h"

namespace retarget {
namespace {

// Delivers `count` 8x8 frames whose pixels hold their index; fails at `fail_at` if >= 0.
class CountingSource : public FrameSource {
 public:
  CountingSource(int count, std::atomic<int>* produced, int fail_at = -1)
      : count_(count), produced_(produced), fail_at_(fail_at) {}
  std::string_view name() const override { return "counting"; }
  StreamInfo open(StageContext&) override {
    StreamInfo s;
    s.width = s.height = 8;
    s.time_base = {1, 25};
    s.frames_expected = count_;
    return s;
  }
  bool next(Frame& frame, StageContext&) override {
    if (next_ == fail_at_) throw RunError("source failed");
    if (next_ >= count_) return false;
    frame.image = cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(next_ % 256));
    frame.pts = next_++;
    if (produced_) ++*produced_;
    return true;
  }

 private:
  int count_, next_ = 0;
  std::atomic<int>* produced_;
  int fail_at_;
};

// Adds `amount` to every pixel; fails at frame `fail_at` if >= 0; records close().
class AddStage : public FrameStage {
 public:
  AddStage(std::string name, int amount, Contract contract, int fail_at = -1)
      : name_(std::move(name)),
        amount_(amount),
        contract_(std::move(contract)),
        fail_at_(fail_at) {}
  std::string_view name() const override { return name_; }
  Contract contract() const override { return contract_; }
  void process(Frame& frame, StageContext&) override {
    if (frame.index == fail_at_)
      throw RunError(name_ + " failed at frame " + std::to_string(fail_at_));
    frame.image += cv::Scalar::all(amount_);
    frame.status = FrameStatus::kOk;
    std::lock_guard<std::mutex> lock(mutex_);
    threads.insert(std::this_thread::get_id());
  }
  bool light() const override { return is_light; }
  StageSummary close(StageContext&) override {
    closed = true;
    return {{{"frames", 1}}, {}};
  }
  bool closed = false;
  bool is_light = false;
  std::set<std::thread::id> threads;  // that ran process()

 private:
  std::mutex mutex_;
  std::string name_;
  int amount_;
  Contract contract_;
  int fail_at_;
};

struct Chain {
  std::vector<std::unique_ptr<FrameStage>> stages;
  std::vector<AddStage*> raw;
  AddStage* Add(std::string name, int amount, Contract c, int fail_at = -1) {
    auto s = std::make_unique<AddStage>(std::move(name), amount, std::move(c), fail_at);
    raw.push_back(s.get());
    stages.push_back(std::move(s));
    return raw.back();
  }
};

// Two kinds of per-frame data, for contracts.
struct Found {
  static constexpr const char* kSlot = "track";
};
struct Fitted {
  static constexpr const char* kSlot = "fit";
};
const Contract kImageToTrack{{ImageSlot()}, {SlotOf<Found>()}};
const Contract kTrackToFit{{SlotOf<Found>()}, {SlotOf<Fitted>()}};

}  // namespace

TEST_CASE("Frames pass every stage in order, threaded or not", "[runner]") {
  for (bool threaded : {true, false}) {
    INFO("threaded " << threaded);
    Chain chain;
    chain.Add("a", 1, kImageToTrack);
    chain.Add("b", 10, kTrackToFit);
    Runner runner(std::make_unique<CountingSource>(57, nullptr), std::move(chain.stages),
                  {threaded, 3});
    std::vector<int64_t> seen;
    std::vector<int> values;
    std::atomic<bool> cancel{false};
    const RunSummary summary = runner.Run(cancel, [&](const Frame& f) {
      seen.push_back(f.index);
      values.push_back(f.image.at<cv::Vec3b>(0, 0)[0]);
      REQUIRE(f.stage_ms.size() == 3);
      CHECK(f.stage_ms[1].first == "a");
    });
    REQUIRE(seen.size() == 57);
    for (int i = 0; i < 57; ++i) {
      CHECK(seen[i] == i);
      CHECK(values[i] == i + 11);
    }
    CHECK(summary.frames == 57);
    CHECK(summary.status_counts[static_cast<int>(FrameStatus::kOk)] == 57);
    CHECK(summary.timings.size() == 3);
    CHECK(summary.timings[2].frames == 57);
    CHECK(chain.raw[0]->closed);
    CHECK(chain.raw[1]->closed);
    CHECK(summary.stages.size() == 3);
  }
}

TEST_CASE("A stage whose needs no earlier stage provides is refused before frame 0", "[runner]") {
  Chain chain;
  chain.Add("fit", 0, kTrackToFit);
  chain.Add("track", 0, kImageToTrack);
  std::atomic<int> produced{0};
  Runner runner(std::make_unique<CountingSource>(5, &produced), std::move(chain.stages));
  try {
    runner.Open();
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()) == "stage 'fit' needs 'track', which no earlier stage provides");
  }
  CHECK(produced == 0);
}

TEST_CASE("The first failure stops the run, is rethrown once and skips the flushes", "[runner]") {
  for (bool threaded : {true, false}) {
    INFO("threaded " << threaded);
    Chain chain;
    chain.Add("a", 1, kImageToTrack);
    chain.Add("b", 1, kTrackToFit, 20);
    Runner runner(std::make_unique<CountingSource>(1000, nullptr), std::move(chain.stages),
                  {threaded, 2});
    std::atomic<bool> cancel{false};
    int observed = 0;
    CHECK_THROWS_WITH(runner.Run(cancel, [&](const Frame&) { ++observed; }),
                      "b failed at frame 20");
    // Threaded, frames still queued behind the failure are dropped with it.
    if (threaded)
      CHECK(observed <= 20);
    else
      CHECK(observed == 20);
    CHECK_FALSE(chain.raw[0]->closed);
    CHECK_FALSE(chain.raw[1]->closed);
  }
  Chain chain;
  chain.Add("a", 1, kImageToTrack);
  Runner runner(std::make_unique<CountingSource>(100, nullptr, 7), std::move(chain.stages));
  std::atomic<bool> cancel{false};
  CHECK_THROWS_WITH(runner.Run(cancel), "source failed");
}

TEST_CASE("Cancellation stops between frames with Interrupted", "[runner]") {
  for (bool threaded : {true, false}) {
    Chain chain;
    chain.Add("a", 1, kImageToTrack);
    Runner runner(std::make_unique<CountingSource>(100000, nullptr), std::move(chain.stages),
                  {threaded, 2});
    std::atomic<bool> cancel{false};
    int observed = 0;
    CHECK_THROWS_AS(runner.Run(cancel,
                               [&](const Frame&) {
                                 if (++observed == 10) cancel = true;
                               }),
                    Interrupted);
    CHECK(observed < 100);
  }
}

TEST_CASE("Buffering is bounded by the queues, not by the clip", "[runner]") {
  // The observer is slow; the source must not run ahead by more than the queues hold.
  std::atomic<int> produced{0};
  Chain chain;
  chain.Add("a", 1, kImageToTrack);
  chain.Add("b", 1, kTrackToFit);
  const int queue = 3;
  Runner runner(std::make_unique<CountingSource>(200, &produced), std::move(chain.stages),
                {true, queue});
  std::atomic<bool> cancel{false};
  int observed = 0, worst_lead = 0;
  runner.Run(cancel, [&](const Frame&) {
    ++observed;
    worst_lead = std::max(worst_lead, produced.load() - observed);
  });
  // Three links of `queue` frames, plus one frame in the hands of each of three threads.
  CHECK(worst_lead <= 3 * queue + 3);
  CHECK(observed == 200);
}

TEST_CASE("Light stages run on the next stage's thread, and fewer frames are held", "[runner]") {
  // light, heavy, light, light: one thread runs them all (a on b's, and the light ones at
  // the end on the last), besides the source's.
  std::atomic<int> produced{0};
  Chain chain;
  chain.Add("a", 1, kImageToTrack)->is_light = true;
  chain.Add("b", 1, kTrackToFit);
  chain.Add("c", 1, {})->is_light = true;
  chain.Add("d", 1, {})->is_light = true;
  const int queue = 2;
  Runner runner(std::make_unique<CountingSource>(100, &produced), std::move(chain.stages),
                {true, queue});
  std::atomic<bool> cancel{false};
  int observed = 0, worst_lead = 0;
  std::vector<int> values;
  runner.Run(cancel, [&](const Frame& f) {
    ++observed;
    worst_lead = std::max(worst_lead, produced.load() - observed);
    values.push_back(f.image.at<cv::Vec3b>(0, 0)[0]);
  });
  REQUIRE(values.size() == 100);
  for (int i = 0; i < 100; ++i) CHECK(values[i] == (i + 4) % 256);
  for (auto* stage : chain.raw) CHECK(stage->threads.size() == 1);
  CHECK(chain.raw[0]->threads == chain.raw[1]->threads);
  CHECK(chain.raw[2]->threads == chain.raw[1]->threads);  // the light ones at the end
  CHECK(chain.raw[3]->threads == chain.raw[1]->threads);
  CHECK(*chain.raw[1]->threads.begin() != std::this_thread::get_id());
  for (auto* stage : chain.raw) CHECK(stage->closed);
  // Two links of `queue` frames and a frame in the hands of each of two threads (the
  // source's and the stages'); a thread for each stage would hold up to 5 * queue + 5.
  CHECK(worst_lead <= 2 * queue + 2);
}

}  // namespace retarget

namespace retarget {
namespace {
struct Count {
  static constexpr const char* kSlot = "count";
  int n = 0;
};
}  // namespace

TEST_CASE("A frame carries one value per slot type, put, found and replaced", "[runner][frame]") {
  Frame frame;
  CHECK(frame.Find<Count>() == nullptr);
  CHECK_THROWS_WITH(frame.Get<Count>(), Catch::Contains("frame has no 'count'"));
  frame.Put(Count{3});
  REQUIRE(frame.Find<Count>());
  CHECK(frame.Get<Count>().n == 3);
  frame.Put(Count{5}).n += 1;  // replaced, and the new value is returned
  CHECK(frame.Get<Count>().n == 6);
  frame.Find<Count>()->n = 7;
  const Frame copy = frame;  // frames are copied with their slots
  CHECK(copy.Get<Count>().n == 7);
  CHECK(SlotOf<Count>() == SlotOf<Count>());
  CHECK_FALSE(SlotOf<Count>() == ImageSlot());
}

}  // namespace retarget

namespace retarget {
namespace {

// Puts a Fitted whatever its contract says; counts its commits.
class PuttingStage : public FrameStage {
 public:
  explicit PuttingStage(Contract contract) : contract_(std::move(contract)) {}
  std::string_view name() const override { return "putter"; }
  Contract contract() const override { return contract_; }
  void process(Frame& frame, StageContext&) override { frame.Put(Fitted{}); }
  void commit() override { ++commits; }
  int commits = 0;

 private:
  Contract contract_;
};

}  // namespace

TEST_CASE("A stage may put only what its contract provides, and commits after the run",
          "[runner]") {
  for (bool threaded : {true, false}) {
    INFO("threaded " << threaded);
    std::atomic<bool> cancel{false};
    {
      std::vector<std::unique_ptr<FrameStage>> stages;
      stages.push_back(std::make_unique<PuttingStage>(kImageToTrack));  // declares Found only
      Runner runner(std::make_unique<CountingSource>(3, nullptr), std::move(stages), {threaded, 1});
      CHECK_THROWS_WITH(runner.Run(cancel),
                        "putter: a stage put 'fit' into a frame, which its contract does not "
                        "provide");
    }
    std::vector<std::unique_ptr<FrameStage>> stages;
    auto declared = std::make_unique<PuttingStage>(Contract{{ImageSlot()}, {SlotOf<Fitted>()}});
    PuttingStage* stage = declared.get();
    stages.push_back(std::move(declared));
    Runner runner(std::make_unique<CountingSource>(3, nullptr), std::move(stages), {threaded, 1});
    CHECK(runner.Run(cancel).frames == 3);
    CHECK(stage->commits == 0);  // the caller commits, once it is content with the run
    runner.Commit();
    CHECK(stage->commits == 1);
  }
}

}  // namespace retarget

namespace retarget {
namespace {

// Records the frames it sees, and whether they were warm-up frames.
class RecordingStage : public FrameStage {
 public:
  RecordingStage(bool sees_warm_up, std::vector<std::pair<int64_t, bool>>* seen)
      : sees_(sees_warm_up), seen_(seen) {}
  std::string_view name() const override { return sees_ ? "state" : "output"; }
  Contract contract() const override { return {{ImageSlot()}, {}}; }
  bool sees_warm_up() const override { return sees_; }
  void process(Frame& frame, StageContext&) override {
    seen_->emplace_back(frame.index, frame.warm_up);
  }

 private:
  bool sees_;
  std::vector<std::pair<int64_t, bool>>* seen_;
};

std::vector<std::pair<int64_t, bool>> Frames(int64_t from, int64_t to, int64_t warm_before) {
  std::vector<std::pair<int64_t, bool>> frames;
  for (int64_t i = from; i < to; ++i) frames.emplace_back(i, i < warm_before);
  return frames;
}

}  // namespace

TEST_CASE("A range runs its warm-up through the stages that keep state, and writes only itself",
          "[unit][runner][range]") {
  for (const bool threaded : {true, false}) {
    std::vector<std::pair<int64_t, bool>> state, output;
    std::vector<std::unique_ptr<FrameStage>> stages;
    stages.push_back(std::make_unique<RecordingStage>(true, &state));
    stages.push_back(std::make_unique<RecordingStage>(false, &output));
    Runner runner(std::make_unique<CountingSource>(40, nullptr), std::move(stages), {threaded, 1});
    FrameRange range = ParseFrameRange("20:30");
    range.warm_up_frames = 5;
    runner.Restrict(range);
    const RunSummary summary = runner.Run(std::atomic<bool>(false));
    CHECK(state == Frames(15, 30, 20));  // frames numbered as the source delivers them
    CHECK(output == Frames(20, 30, 0));
    CHECK(summary.frames == 10);
    CHECK(summary.warm_up_frames == 5);
  }
}

TEST_CASE("Ranges parse in frames or seconds, and place frames as the report times them",
          "[unit][range]") {
  StreamInfo stream;
  stream.time_base = {1, 1000};
  stream.frame_rate = {25, 1};
  using Place = FrameRange::Place;
  FrameRange seconds = ParseFrameRange("12.5s:30s");
  seconds.warm_up_frames = 25;  // one second at 25 fps
  CHECK(seconds.PlaceOf(0, 11499, stream) == Place::kBefore);
  CHECK(seconds.PlaceOf(0, 11500, stream) == Place::kWarmUp);
  CHECK(seconds.PlaceOf(0, 12500, stream) == Place::kInside);  // 12.5 s itself is inside
  CHECK(seconds.PlaceOf(0, 29999, stream) == Place::kInside);
  CHECK(seconds.PlaceOf(0, 30000, stream) == Place::kAfter);
  const FrameRange open = ParseFrameRange("750:");
  CHECK(open.PlaceOf(749, 0, stream) == Place::kBefore);
  CHECK(open.PlaceOf(1 << 30, 0, stream) == Place::kInside);
  CHECK(open.ToString() == "750:");
  CHECK(ParseFrameRange("0:750").ToString() == "0:750");
  CHECK(ParseFrameRange("0:750").whole() == false);
  for (const char* bad : {"", "5", "1:2:3", "3:2", "2:2", "1s:20", "-1:5", "1.5:3", "a:b", ":5"})
    CHECK_THROWS_WITH(ParseFrameRange(bad), Catch::Contains("--range"));
}

}  // namespace retarget
