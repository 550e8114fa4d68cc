#include "stages/composite/composite_stage.h"

#include <algorithm>

namespace retarget {

void CompositeStage::process(Frame& frame, StageContext&) {
  if (frame.face.roi.empty() || frame.status == FrameStatus::kPassthrough) {
    since_lost_ = 0;
    return;
  }
  ++since_lost_;
  const double opacity =
      options_.fade_frames > 0 ? std::min(1.0, double(since_lost_) / options_.fade_frames) : 1.0;
  SynthesizedFace face;
  face.roi = frame.face.roi;
  face.bgr = frame.face.bgr;
  face.mask = frame.face.mask;
  const CompositeResult drawn =
      CompositeFace(frame.image, face, frame.fit.points, outline_, options_, opacity);
  frame.changed |= drawn.roi;
}

}  // namespace retarget
