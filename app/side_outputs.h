// The job's side outputs, each a stage after the encoder that reads the finished frames and
// writes one file through a SafeOutput, put in place by commit() when the run succeeded:
// --report (report.h), --plot (pose_plot.h), --debug-video (debug_video.h), and the track
// of `retarget track` and of the main job's first pass.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "app/pose_plot.h"
#include "app/report.h"
#include "pipeline/stage.h"
#include "stages/track/track_io.h"

namespace retarget {

// --report: a JSON line per frame.
class ReportStage : public FrameStage {
 public:
  ReportStage(const std::string& path, bool overwrite, const Rig& rig, Json neutral)
      : writer_(path, overwrite, rig, std::move(neutral)) {}
  std::string_view name() const override { return "report"; }
  bool light() const override { return true; }
  bool reads_whole_image() const override { return false; }
  bool sees_warm_up() const override { return false; }  // an output
  Contract contract() const override { return {{ImageSlot()}, {}}; }
  void open(const StreamInfo& stream, StageContext&) override { stream_ = stream; }
  void process(Frame& frame, StageContext&) override { writer_.Write(frame, stream_); }
  void commit() override { writer_.Commit(); }

 private:
  ReportWriter writer_;
  StreamInfo stream_;
};

// --plot: the angles and weights over time, drawn at the end.
class PlotStage : public FrameStage {
 public:
  PlotStage(std::string path, bool overwrite, std::vector<std::string> expressions)
      : path_(std::move(path)), overwrite_(overwrite), plot_(std::move(expressions)) {}
  std::string_view name() const override { return "plot"; }
  bool light() const override { return true; }
  bool reads_whole_image() const override { return false; }
  bool sees_warm_up() const override { return false; }  // an output
  Contract contract() const override { return {{ImageSlot()}, {}}; }
  void open(const StreamInfo& stream, StageContext&) override { stream_ = stream; }
  void process(Frame& frame, StageContext&) override { plot_.Add(frame, stream_); }
  void commit() override;

 private:
  std::string path_;
  bool overwrite_;
  PosePlot plot_;
  StreamInfo stream_;
};

// The tracked faces in frame order, those followed back into earlier frames included
// (track_backfill.h), handed to `take`; `commit` runs when the run succeeded.
class TrackedFacesStage : public FrameStage {
 public:
  explicit TrackedFacesStage(std::function<void(const TrackedFace&)> take,
                             std::function<void()> commit = {})
      : take_(std::move(take)), commit_(std::move(commit)) {}
  std::string_view name() const override { return "faces"; }
  bool light() const override { return true; }
  bool sees_warm_up() const override { return false; }  // an output
  Contract contract() const override;
  void process(Frame& frame, StageContext&) override;
  void commit() override {
    if (commit_) commit_();
  }

 private:
  std::function<void(const TrackedFace&)> take_;
  std::function<void()> commit_;
};

// Every frame's pts in order, and which are key frames (a plan's frame count, its
// segments' first and last times, and where their decoding may start).
struct FrameTimes {
  std::vector<int64_t> pts;
  std::vector<FrameRange::KeyFrame> key_frames;
};
class FrameTimesStage : public FrameStage {
 public:
  explicit FrameTimesStage(FrameTimes* times) : times_(times) {}
  std::string_view name() const override { return "times"; }
  bool light() const override { return true; }
  bool sees_warm_up() const override { return false; }  // an output
  Contract contract() const override { return {}; }
  void process(Frame& frame, StageContext&) override {
    if (frame.key) times_->key_frames.push_back({frame.index, frame.pts});
    times_->pts.push_back(frame.pts);
  }

 private:
  FrameTimes* times_;
};

}  // namespace retarget
