#include "pipeline/runner.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "base/error.h"
#include "pipeline/bounded_queue.h"
#include "pipeline/logging.h"

namespace retarget {

const OptionTable<RunOptions>& TableOf(const RunOptions&) {
  static const auto table = OptionTable<RunOptions>("run")
                                .Bool("threaded", &RunOptions::threaded,
                                      "run the stages on threads of their own (a light one on the "
                                      "next one's; false: everything on one thread)")
                                .Int("queue_frames", &RunOptions::queue_frames, 1, 64,
                                     "frames buffered between two stages");
  return table;
}

namespace {

// Frames the first link of a live run holds before dropping: 0.2 s at 30 fps.
constexpr int kLiveBurst = 6;

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// The first failure of any thread, kept for Run() to rethrow.
class FirstError {
 public:
  void Set(std::exception_ptr e) {
    std::lock_guard lock(mutex_);
    if (!error_) error_ = std::move(e);
  }
  std::exception_ptr Get() {
    std::lock_guard lock(mutex_);
    return error_;
  }

 private:
  std::mutex mutex_;
  std::exception_ptr error_;
};

}  // namespace

Runner::Runner(std::unique_ptr<FrameSource> source, std::vector<std::unique_ptr<FrameStage>> stages,
               RunOptions options)
    : source_(std::move(source)), stages_(std::move(stages)), options_(options) {
  contexts_.resize(stages_.size() + 1);
  timings_.resize(stages_.size() + 1);
  contexts_[0].log = StageLogger(source_->name());
  timings_[0].name = source_->name();
  for (size_t i = 0; i < stages_.size(); ++i) {
    contexts_[i + 1].log = StageLogger(stages_[i]->name());
    timings_[i + 1].name = stages_[i]->name();
    provides_.push_back(stages_[i]->contract().provides);
  }
}

Runner::~Runner() = default;

void Runner::CheckContracts() const {
  std::set<SlotId> available = source_->contract().provides;
  for (const auto& stage : stages_) {
    for (const SlotId& need : stage->contract().needs) {
      if (!available.count(need))
        throw ConfigError("stage '" + std::string(stage->name()) + "' needs '" + need.name +
                          "', which no earlier stage provides");
    }
    for (const SlotId& p : stage->contract().provides) available.insert(p);
  }
}

const StreamInfo& Runner::Open() {
  CheckContracts();
  stream_ = source_->open(contexts_[0]);
  for (auto& ctx : contexts_) ctx.stream = &stream_;
  for (size_t i = 0; i < stages_.size(); ++i) stages_[i]->open(stream_, contexts_[i + 1]);
  opened_ = true;
  return stream_;
}

void Runner::Restrict(const FrameRange& range) {
  range_ = range;
  first_index_ = source_->restrict(range);
}

void Runner::ProcessStage(size_t i, Frame& frame) {
  if (frame.warm_up && !stages_[i]->sees_warm_up()) return;
  const auto start = std::chrono::steady_clock::now();
  frame.RestrictPuts(&provides_[i]);
  try {
    stages_[i]->process(frame, contexts_[i + 1]);
  } catch (const std::logic_error& e) {  // a wiring error: say which stage
    throw std::logic_error(std::string(stages_[i]->name()) + ": " + e.what());
  }
  frame.RestrictPuts(nullptr);
  const double ms = MillisecondsSince(start);
  frame.stage_ms.emplace_back(stages_[i]->name(), ms);
  timings_[i + 1].total_ms += ms;
  ++timings_[i + 1].frames;
}

void Runner::Commit() {
  for (auto& stage : stages_) stage->commit();
}

RunSummary Runner::Run(const std::atomic<bool>& cancel,
                       const std::function<void(const Frame&)>& observer) {
  if (!opened_) Open();
  for (auto& ctx : contexts_) ctx.cancel = &cancel;
  const auto run_start = std::chrono::steady_clock::now();
  RunSummary summary;
  int64_t next_index = first_index_;

  // Reads the next frame of the range from the source; false at the end of the stream or
  // of the range.
  auto read = [&](Frame& frame) {
    for (;;) {
      if (cancel.load()) {
        if (!options_.live) throw Interrupted("interrupted");
        summary.stopped = true;
        return false;
      }
      const auto start = std::chrono::steady_clock::now();
      frame = Frame{};
      frame.index = next_index;
      if (!source_->next(frame, contexts_[0])) return false;
      ++next_index;
      const FrameRange::Place place = range_.PlaceOf(frame.index, frame.pts, stream_);
      if (place == FrameRange::Place::kAfter) return false;
      if (place == FrameRange::Place::kBefore) continue;
      frame.warm_up = place == FrameRange::Place::kWarmUp;
      const double ms = MillisecondsSince(start);
      frame.stage_ms.emplace_back(source_->name(), ms);
      timings_[0].total_ms += ms;
      ++timings_[0].frames;
      frame.arrived = std::chrono::steady_clock::now();
      if (const auto due = source_->due(frame); due && *due > frame.arrived) {
        std::this_thread::sleep_until(*due);
        frame.arrived = *due;
      }
      return true;
    }
  };
  auto finish = [&](const Frame& frame) {
    if (frame.warm_up) {
      ++summary.warm_up_frames;
      return;
    }
    ++summary.frames;
    ++summary.status_counts[static_cast<size_t>(frame.status)];
    if (observer) observer(frame);
  };
  std::vector<StageSummary> closes = options_.threaded ? RunThreaded(read, finish, &summary.dropped)
                                                       : RunOnOneThread(read, finish);
  summary.stopped = summary.stopped || cancel.load();
  summary.stages.emplace_back(source_->name(), source_->close(contexts_[0]));
  for (size_t i = 0; i < stages_.size(); ++i)
    summary.stages.emplace_back(stages_[i]->name(), std::move(closes[i]));
  summary.timings = timings_;
  summary.wall_s = MillisecondsSince(run_start) / 1000.0;
  return summary;
}

std::vector<StageSummary> Runner::RunOnOneThread(const ReadFrame& read, const FinishFrame& finish) {
  Frame frame;
  while (read(frame)) {
    for (size_t i = 0; i < stages_.size(); ++i) ProcessStage(i, frame);
    finish(frame);
  }
  std::vector<StageSummary> closes;
  for (size_t i = 0; i < stages_.size(); ++i) closes.push_back(stages_[i]->close(contexts_[i + 1]));
  return closes;
}

// The stages each thread runs, in order: a light stage shares the next stage's thread, and
// light stages at the end the last thread's.
std::vector<std::pair<size_t, size_t>> Runner::ThreadGroups() const {
  std::vector<std::pair<size_t, size_t>> groups;
  size_t first = 0;
  for (size_t i = 0; i < stages_.size(); ++i)
    if (!stages_[i]->light()) groups.emplace_back(first, i + 1), first = i + 1;
  if (first < stages_.size()) {
    if (groups.empty()) groups.emplace_back(first, stages_.size());
    groups.back().second = stages_.size();
  }
  return groups;
}

std::vector<StageSummary> Runner::RunThreaded(const ReadFrame& read, const FinishFrame& finish,
                                              int64_t* dropped) {
  const std::vector<std::pair<size_t, size_t>> groups = ThreadGroups();
  // links[0]: source -> group 0, ..., links[n]: last group -> this thread.
  std::vector<std::unique_ptr<BoundedQueue<Frame>>> links;
  for (size_t i = 0; i <= groups.size(); ++i)
    links.push_back(std::make_unique<BoundedQueue<Frame>>(options_.queue_frames));
  // Live, the first link takes a short burst (a stream's first frames come together, and the
  // first frame's face search is slow) before frames are dropped.
  if (options_.live)
    links[0] = std::make_unique<BoundedQueue<Frame>>(std::max(options_.queue_frames, kLiveBurst));
  FirstError error;
  std::vector<StageSummary> closes(stages_.size());
  auto abort_all = [&] {
    for (auto& link : links) link->abort();
  };
  std::vector<std::thread> threads;
  threads.emplace_back([&] {
    try {
      Frame frame;
      while (read(frame)) {
        if (!options_.live) {
          if (!links[0]->push(std::move(frame))) return;
        } else if (!links[0]->try_push(std::move(frame))) {
          if (error.Get()) return;
          ++*dropped;  // the source reads on: a live input waits for no one
        }
      }
      links[0]->close();
    } catch (...) {
      error.Set(std::current_exception());
      abort_all();
    }
  });
  for (size_t g = 0; g < groups.size(); ++g) {
    threads.emplace_back([&, g] {
      const auto [first, end] = groups[g];
      try {
        while (std::optional<Frame> frame = links[g]->pop()) {
          for (size_t i = first; i < end; ++i) ProcessStage(i, *frame);
          if (!links[g + 1]->push(std::move(*frame))) return;
        }
        if (error.Get()) return;  // aborted upstream: no flush
        for (size_t i = first; i < end; ++i) closes[i] = stages_[i]->close(contexts_[i + 1]);
        links[g + 1]->close();
      } catch (...) {
        error.Set(std::current_exception());
        abort_all();
      }
    });
  }
  try {
    while (std::optional<Frame> frame = links.back()->pop()) finish(*frame);
  } catch (...) {
    error.Set(std::current_exception());
    abort_all();
  }
  for (auto& t : threads) t.join();
  if (auto e = error.Get()) std::rethrow_exception(e);
  return closes;
}

}  // namespace retarget
