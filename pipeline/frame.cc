#include "pipeline/frame.h"

#include <stdexcept>
#include <string>

namespace retarget {

const char* ToString(FrameStatus status) {
  switch (status) {
    case FrameStatus::kOk:
      return "ok";
    case FrameStatus::kHeld:
      return "held";
    case FrameStatus::kPassthrough:
      return "passthrough";
  }
  return "?";
}

SlotId ImageSlot() { return {std::type_index(typeid(cv::Mat)), "image"}; }

void Frame::MissingSlot(const char* name) {
  throw std::logic_error(std::string("frame has no '") + name +
                         "': a stage read what no earlier stage provides");
}

void Frame::UndeclaredPut(const char* name) {
  throw std::logic_error(std::string("a stage put '") + name +
                         "' into a frame, which its contract does not provide");
}

}  // namespace retarget
