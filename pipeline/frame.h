// One video frame on its way through the pipeline, with what each stage found for it.
//
// The pipeline knows pixels and time, nothing of what the stages look for. What a stage
// finds rides on the frame in a typed slot: any copyable type T with
//   static constexpr const char* kSlot = "name";
// is put with frame.Put(value) and read with frame.Find<T>() / frame.Get<T>(). Stages declare
// the slots they need and provide (SlotOf<T>()), and the runner checks the chain before frame 0
// (MediaPipe's calculator contracts).
#pragma once

#include <chrono>
#include <opencv2/core.hpp>

#include <any>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <typeindex>
#include <utility>
#include <vector>

namespace retarget {

// What became of a frame.
enum class FrameStatus {
  kOk,           // the frame's content was replaced
  kHeld,         // nothing found in it: the last good result was held
  kPassthrough,  // frame copied unchanged
};
inline constexpr int kFrameStatusCount = 3;
const char* ToString(FrameStatus status);

// A kind of per-frame data, for contracts.
struct SlotId {
  std::type_index type;
  const char* name;
  bool operator<(const SlotId& other) const { return type < other.type; }
  bool operator==(const SlotId& other) const { return type == other.type; }
};
template <class T>
SlotId SlotOf() {
  return {std::type_index(typeid(T)), T::kSlot};
}
// The frame's own pixels (Frame::image), which every source provides.
SlotId ImageSlot();

struct Frame {
  int64_t index = 0;     // 0-based, in decode order of presentation
  cv::Mat image;         // 8-bit BGR, upright
  int64_t pts = 0;       // presentation time in StreamInfo::time_base
  int64_t duration = 0;  // in StreamInfo::time_base, 0 when unknown
  bool corrupt = false;  // the decoder reported damage (concealed or repeated frame)
  bool key = false;      // a key frame: a source may start decoding here
  // Before a range's first frame (frame_range.h): through the stages for their state only.
  bool warm_up = false;
  FrameStatus status = FrameStatus::kPassthrough;
  // When the source delivered it: a live run's latency is measured from here.
  std::chrono::steady_clock::time_point arrived{};

  // Milliseconds each stage spent on this frame, in pipeline order.
  std::vector<std::pair<std::string, double>> stage_ms;

  // Puts (or replaces) the frame's T. While a stage processes the frame, only the slots its
  // contract provides may be put (a wiring error otherwise: std::logic_error).
  template <class T>
  T& Put(T value) {
    if (may_put_ && !may_put_->count(SlotOf<T>())) UndeclaredPut(T::kSlot);
    for (auto& [type, slot] : slots_)
      if (type == typeid(T)) return slot.template emplace<T>(std::move(value));
    slots_.emplace_back(std::type_index(typeid(T)), std::any(std::move(value)));
    return *std::any_cast<T>(&slots_.back().second);
  }
  // The frame's T, or null when no stage has put one.
  template <class T>
  const T* Find() const {
    for (const auto& [type, slot] : slots_)
      if (type == typeid(T)) return std::any_cast<T>(&slot);
    return nullptr;
  }
  template <class T>
  T* Find() {
    return const_cast<T*>(static_cast<const Frame*>(this)->Find<T>());
  }
  // Set by the runner around each stage's process(): the slots it declared it provides.
  void RestrictPuts(const std::set<SlotId>* allowed) { may_put_ = allowed; }

  // The frame's T; a stage reads what its contract needs, so a missing one is a wiring
  // error (std::logic_error).
  template <class T>
  const T& Get() const {
    if (const T* found = Find<T>()) return *found;
    MissingSlot(T::kSlot);
  }

 private:
  [[noreturn]] static void MissingSlot(const char* name);
  [[noreturn]] static void UndeclaredPut(const char* name);
  std::vector<std::pair<std::type_index, std::any>> slots_;
  const std::set<SlotId>* may_put_ = nullptr;
};

}  // namespace retarget
