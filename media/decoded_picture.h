// The decoded picture a frame's image was converted from, as a frame slot (framework/frame.h)
// the decode source puts: the encoder takes its pixels unchanged outside `changed`, which
// spares converting the whole frame back and the rounding of a round trip. A stage that
// draws into the frame's image adds what it drew to `changed`.
#pragma once

#include <opencv2/core.hpp>

#include <memory>

struct AVFrame;  // libav's

namespace retarget {

struct DecodedPicture {
  static constexpr const char* kSlot = "decoded picture";
  std::shared_ptr<const AVFrame> picture;  // as decoded: not turned or resized
  cv::Rect changed;                        // what the stages drew into the image
};

// Adds `drawn` to what the frame's stages changed, when the frame has a decoded picture.
template <class FrameT>
void MarkChanged(FrameT& frame, const cv::Rect& drawn) {
  if (auto* decoded = frame.template Find<DecodedPicture>()) decoded->changed |= drawn;
}

}  // namespace retarget
