#include "stages/composite/composite_stage.h"

#include <algorithm>

#include "media/decoded_picture.h"

namespace retarget {

const OptionTable<CompositeOptions>& TableOf(const CompositeOptions&) {
  static const auto table =
      OptionTable<CompositeOptions>("composite")
          .Choice("mode", &CompositeOptions::mode,
                  {{"feather", BlendMode::kFeather}, {"poisson", BlendMode::kPoisson}},
                  "how the face edge blends: soft alpha edge, or Poisson (gradient) blending")
          .Real("feather_frac", &CompositeOptions::feather_frac, 0.0, 1.0,
                "width of the soft edge inside the face outline, a share of the eyes' distance")
          .Bool("color_correct", &CompositeOptions::color_correct,
                "take the performer's skin tone and shading (the subject's detail stays)")
          .Real("color_sigma_frac", &CompositeOptions::color_sigma_frac, 0.05, 2.0,
                "size of the tone and shading taken from the performer, a share of the eyes' "
                "distance (finer detail stays the subject's)")
          .Bool("match_grain", &CompositeOptions::match_grain,
                "match the face's sharpness and grain to the performer's skin")
          .Bool("occlusion", &CompositeOptions::occlusion,
                "keep the frame where something far from the performer's skin colour covers it")
          .Real("occlusion_sigmas", &CompositeOptions::occlusion_sigmas, 1.0, 20.0,
                "distance from the performer's skin colour, in spreads, that counts as cover")
          .Choice("glasses", &CompositeOptions::glasses,
                  {{"keep", GlassesMode::kKeep}, {"remove", GlassesMode::kRemove}},
                  "the performer's glasses (with occlusion): their frames kept whole over the "
                  "face, or left out of it; either way the lenses show the subject's eyes")
          .Real("temporal_smoothing", &CompositeOptions::temporal_smoothing, 0.0, 100.0,
                "video: the tone's statistics follow the frames with a delay of about this many "
                "frames (no flicker)")
          .Int("fade_frames", &CompositeOptions::fade_frames, 0, 1000,
               "video: frames over which the face fades back in after frames without one");
  return table;
}

void CompositeStage::process(Frame& frame, StageContext&) {
  const SynthesizedFace& face = frame.Get<SynthesizedFace>();
  if (face.roi.empty() || frame.status == FrameStatus::kPassthrough) {
    since_lost_ = 0;
    frame.Put(CompositeResult{});
    return;
  }
  ++since_lost_;
  const double opacity =
      options_.fade_frames > 0 ? std::min(1.0, double(since_lost_) / options_.fade_frames) : 1.0;
  const TrackResult& track = frame.Get<TrackResult>();
  static const Points kNone;
  const Points& performer = track.found ? track.points : kNone;
  ColourIn(frame, CompositeReads(face, performer, layout_, frame.image.size()), colour_);
  const CompositeResult& drawn =
      frame.Put(CompositeFace(frame.image, face, performer, layout_, options_, opacity, &state_));
  MarkChanged(frame, drawn.roi);
}

}  // namespace retarget
