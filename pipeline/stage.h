// The stage interfaces. A run is one FrameSource followed by FrameStages, each declaring
// what per-frame data it needs and provides; the runner checks the chain before frame 0.
//
// open() validates and may throw ConfigError or RunError. process() never throws for an
// expected per-frame outcome (no face, solver did not converge): it records it in the frame.
// close() flushes (an encoder writes its last packets there) and is called only after the
// last frame of a run that did not fail. commit() then puts a stage's files in place (an
// output's temporary file renamed, docs/command-line.md): called by Runner::Commit() once the
// whole run has succeeded, so a failed run leaves no output behind.
#pragma once

#include <spdlog/spdlog.h>
#include <chrono>
#include <optional>

#include <atomic>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "base/stream_info.h"
#include "pipeline/frame.h"
#include "pipeline/frame_range.h"

namespace retarget {

// The frame slots (frame.h) a stage reads and the ones it puts.
struct Contract {
  std::set<SlotId> needs;
  std::set<SlotId> provides;
};

// What a stage gets to work with. One per stage.
struct StageContext {
  std::shared_ptr<spdlog::logger> log;        // the stage's own logger
  const StreamInfo* stream = nullptr;         // set before FrameStage::open()
  const std::atomic<bool>* cancel = nullptr;  // set when the run is being stopped
};

// What a stage has to say at the end: counters ("corrupt frames": 3) and warnings.
struct StageSummary {
  std::vector<std::pair<std::string, int64_t>> counts;
  std::vector<std::string> warnings;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::string_view name() const = 0;
  virtual Contract contract() const { return {{}, {ImageSlot()}}; }
  // Opens the input; fails (RunError) before any other work if it cannot be read.
  virtual StreamInfo open(StageContext& ctx) = 0;
  // Fills the next frame; false at the end of the stream.
  virtual bool next(Frame& frame, StageContext& ctx) = 0;
  // When the frame next() filled is due, for a source that hands frames out at their pace
  // (a file read as live): the runner waits until then, outside the source's timing. None:
  // at once.
  virtual std::optional<std::chrono::steady_clock::time_point> due(const Frame&) { return {}; }
  // The run writes only `range`: frames before its warm-up may come without a picture, and
  // the source may start at range.start. Returns the index of the first frame next() will
  // deliver (0: the stream's first).
  virtual int64_t restrict(const FrameRange&) { return 0; }
  virtual StageSummary close(StageContext&) { return {}; }
};

class FrameStage {
 public:
  virtual ~FrameStage() = default;
  virtual std::string_view name() const = 0;
  virtual Contract contract() const = 0;
  virtual void open(const StreamInfo&, StageContext&) {}
  virtual void process(Frame& frame, StageContext& ctx) = 0;
  virtual StageSummary close(StageContext&) { return {}; }
  virtual void commit() {}
  // Whether the stage sees warm-up frames (Frame::warm_up). The stages that carry state from
  // frame to frame must; the outputs do not, since they write only the range.
  virtual bool sees_warm_up() const { return true; }
  // Whether a frame costs the stage well under a millisecond: a threaded run gives it no
  // thread of its own but runs it on the next stage's, since every thread holds frames (a
  // 1080p frame is ~9 MB) and the stage would gain nothing from one.
  virtual bool light() const { return false; }
  // Whether the stage may read any of the frame's pixels without asking for them first
  // (media/decoded_picture.h ColourIn). True, the safe default, has the decoder convert whole
  // frames; a stage that reads no pixels, or asks for those it reads, says false.
  virtual bool reads_whole_image() const { return true; }
};

}  // namespace retarget
