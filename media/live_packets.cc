#include "media/live_packets.h"

namespace retarget {

void LivePackets::Push(const AVPacket* packet) {
  av::PacketPtr copy(av_packet_clone(packet));
  if (!copy) return;
  std::lock_guard lock(mutex_);
  if (queue_.size() >= kMaxQueued) queue_.pop_front();
  queue_.push_back(std::move(copy));
}

bool LivePackets::Pop(AVPacket* out) {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return false;
  av_packet_move_ref(out, queue_.front().get());
  queue_.pop_front();
  return true;
}

}  // namespace retarget
