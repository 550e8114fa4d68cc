// A live input's audio packets, handed from the video reader's demuxer (which alone may read
// the input: a stream cannot be opened twice) to the writer's AudioRemux, across threads.
#pragma once

#include <deque>
#include <mutex>

#include "media/av_util.h"

namespace retarget {

class LivePackets {
 public:
  // The demuxer whose audio streams the packets belong to (set by the reader when it opens;
  // it outlives the run). Null until then.
  void SetInput(const AVFormatContext* input) { input_ = input; }
  const AVFormatContext* input() const { return input_; }

  // A new reference to `packet`, queued.
  void Push(const AVPacket* packet);
  // The oldest packet moved into `out`; false when none is queued.
  bool Pop(AVPacket* out);

 private:
  const AVFormatContext* input_ = nullptr;
  std::mutex mutex_;
  std::deque<av::PacketPtr> queue_;
  // A writer that stopped taking them (its audio disabled) must not grow this without bound.
  static constexpr size_t kMaxQueued = 4096;
};

}  // namespace retarget
