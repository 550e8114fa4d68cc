// Runs one source and a chain of frame stages over a whole stream.
//
// Streaming: frames flow one at a time through bounded queues, one thread per stage when
// `threaded` (so decode, the face stages and encode overlap on both cores; a light stage
// shares the next one's thread), or all on the calling thread otherwise. Memory is bounded by
// queue_frames per link, not clip length. The first failure in any stage stops every thread and is
// rethrown from Run() once.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/frame_range.h"
#include "pipeline/options.h"
#include "pipeline/stage.h"

namespace retarget {

struct RunOptions {
  bool threaded = true;  // one thread per stage; false runs every stage on one thread
  int queue_frames = 1;  // frames buffered between two stages
  // A live run (not a configuration key: the input decides): a frame that finds the first
  // stage still busy is dropped and counted rather than waited for, so the run never falls
  // behind its input; a stop request ends the stream as its end would (the stages close,
  // the outputs are finished) instead of failing the run.
  bool live = false;
};
// The configuration's section for RunOptions.
const OptionTable<RunOptions>& TableOf(const RunOptions&);

struct StageTiming {
  std::string name;
  double total_ms = 0;
  int64_t frames = 0;
  double mean_ms() const { return frames ? total_ms / static_cast<double>(frames) : 0.0; }
};

// A live run's delay from a frame's arrival to its leaving the last stage.
struct LatencyFigures {
  int64_t frames = 0;
  double median_s = NAN, p95_s = NAN, max_s = NAN;
};

// What a run did: the summary that "does the talking" at the end.
struct RunSummary {
  int64_t frames = 0;          // through every stage (a range's warm-up not counted)
  int64_t warm_up_frames = 0;  // before a range, through the stages that keep state
  int64_t dropped = 0;         // live: frames the first stage was too busy to take
  bool stopped = false;        // live: a stop request ended it
  LatencyFigures latency;      // live
  std::array<int64_t, kFrameStatusCount> status_counts{};  // indexed by FrameStatus
  std::vector<StageTiming> timings;                        // source first, then stages in order
  std::vector<std::pair<std::string, StageSummary>> stages;
  double wall_s = 0;
};

class Runner {
 public:
  Runner(std::unique_ptr<FrameSource> source, std::vector<std::unique_ptr<FrameStage>> stages,
         RunOptions options = {});
  ~Runner();

  // Each stage's needs must be provided by the source or an earlier stage (ConfigError).
  void CheckContracts() const;

  // Runs only `range` (before Open): frames before its warm-up are read and dropped, the
  // warm-up goes to the stages that see it (FrameStage::sees_warm_up), reading stops at
  // the range's end.
  void Restrict(const FrameRange& range);
  const FrameRange& range() const { return range_; }
  bool live() const { return options_.live; }

  // Checks contracts, opens the source (so a bad input fails before anything else is
  // touched), then the stages in order. Returns the stream the source delivers.
  const StreamInfo& Open();

  // Runs to the end of the stream. `observer` sees every frame after the last stage, in
  // order, on the calling thread. `cancel` is polled between frames (RunError Interrupted).
  RunSummary Run(const std::atomic<bool>& cancel,
                 const std::function<void(const Frame&)>& observer = {});

  // After Run() succeeded: every stage's commit(), in stage order (the outputs put in place).
  void Commit();

 private:
  using ReadFrame = std::function<bool(Frame&)>;
  using FinishFrame = std::function<void(const Frame&)>;
  void ProcessStage(size_t i, Frame& frame);
  // The frames through every stage, then the stages' closes: on the calling thread, or a
  // thread per group of stages (ThreadGroups: [first, end) each) joined by bounded queues.
  std::vector<StageSummary> RunOnOneThread(const ReadFrame& read, const FinishFrame& finish);
  // `dropped`: live frames the first thread was too busy to take.
  std::vector<StageSummary> RunThreaded(const ReadFrame& read, const FinishFrame& finish,
                                        int64_t* dropped);
  std::vector<std::pair<size_t, size_t>> ThreadGroups() const;

  std::unique_ptr<FrameSource> source_;
  std::vector<std::unique_ptr<FrameStage>> stages_;
  RunOptions options_;
  FrameRange range_;
  int64_t first_index_ = 0;  // of the source's first frame (a range's start)
  StreamInfo stream_;
  std::vector<StageContext> contexts_;      // [0] source, [i + 1] stage i
  std::vector<std::set<SlotId>> provides_;  // [i]: what stage i may put
  std::vector<StageTiming> timings_;
  bool opened_ = false;
};

}  // namespace retarget
