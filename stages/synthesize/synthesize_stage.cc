#include "stages/synthesize/synthesize_stage.h"

namespace retarget {

void SynthesizeStage::process(Frame& frame, StageContext&) {
  frame.face = {};
  if (!frame.fit.ok || !frame.orientation.ok || frame.status == FrameStatus::kPassthrough) return;
  Orientation o;
  o.ok = true;
  o.rotation = frame.orientation.rotation;
  o.angles = {frame.orientation.yaw_deg, frame.orientation.pitch_deg, frame.orientation.roll_deg};
  o.depth = frame.orientation.depth;
  const SynthesisResult r =
      synthesizer_.Render(frame.fit.points, frame.fit.weights, frame.image.size(), o);
  frame.face.roi = r.face.roi;
  frame.face.bgr = r.face.bgr;
  frame.face.mask = r.face.mask;
  frame.face.drawn = r.face.drawn;
  frame.face.culled = r.face.culled;
  for (const auto& s : r.sources) frame.face.sources.emplace_back(s.photo, s.weight);
}

}  // namespace retarget
