#include "pipeline/frame.h"

namespace retarget {

const char* ToString(FrameStatus status) {
  switch (status) {
    case FrameStatus::kOk:
      return "ok";
    case FrameStatus::kHeld:
      return "held";
    case FrameStatus::kInterpolated:
      return "interpolated";
    case FrameStatus::kPassthrough:
      return "passthrough";
  }
  return "?";
}

}  // namespace retarget
