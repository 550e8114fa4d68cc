// Generated clips with ground truth, for the frame-accuracy regression suite.
//
// A performer (one FaceGenerator identity) moves along a smooth pose and expression path;
// a subject (another identity, or the same for self-reenactment) gets a generated rig. Per
// clip this writes:
//   ref.mp4      the reference clip (H.264, with a tone as sound, at the given rate)
//   track.jsonl  the performer's exact points per frame (for --track-file)
//   truth.jsonl  per frame: yaw, pitch, roll, expression weights and the subject's true
//                points (the subject at the performer's pose and expression)
//   truth.mkv    the true output frames, lossless: the subject rendered at that pose and
//                expression over the reference frame
// Frames in [gap_from, gap_to) show no face (it has left the frame).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tests/testing/face_generator.h"

namespace retarget::testing {

// How the performer's expression moves over a clip.
enum class ExpressionPath {
  kStandard,       // smile and open mouth come and go, in turn
  kStartsSmiling,  // a broad smile at frame 0 fading over a second, later small smiles
  kTalking,        // the mouth opening and closing about three times a second
  kBlinking,  // a blink about every 1.3 s, the brows raised and knitted in turn, the eyes looking
              // about
  kLookingAbout,  // as kBlinking without the blinks: dlib reads a generated shut eye as open
};

struct ClipSpec {
  unsigned performer_seed = 7;
  unsigned subject_seed = 1;
  cv::Size size{320, 240};
  std::string rate = "30";  // as ffmpeg takes it, e.g. "30000/1001"
  int frames = 60;
  double scale = 1.1;   // px per mm
  double focal_mm = 0;  // 0: orthographic
  int gap_from = -1, gap_to = -1;
  double yaw_amplitude = 25;
  double yaw_offset = 0;    // the turn is about this yaw (degrees): a head held turned
  bool expressions = true;  // false: a neutral face throughout
  ExpressionPath path_kind = ExpressionPath::kStandard;
  unsigned path_seed = 0;  // 0: the standard path; else a random smooth path of this seed
  // Another person (RenderBystander) at the frame's right edge, partly out of it, facing the
  // camera, left as they are in the output: the track must stay on the performer.
  bool second_person = false;
};

// The pose and expression of frame t.
HeadAngles PoseAt(const ClipSpec& spec, int t);
FaceGenerator::Weights ExpressionAt(const ClipSpec& spec, int t);

void WriteGroundTruthClip(const std::filesystem::path& folder, const ClipSpec& spec);

// The photos of a generated rig.
enum class RigPhotos {
  kTwoPoses,    // neutral, smile and open, each at yaw -20 and +20
  kThreePoses,  // the same, and each at yaw 0 pitch 12 (which fixes the factorization)
  kTwoNeutral,  // neutral at yaw -20 and +20: the paper's two photos
  kOnePortrait  // one frontal neutral photo
};

// A generated rig of identity `seed`.
void WriteGeneratedRig(const std::filesystem::path& folder, unsigned seed, double scale,
                       RigPhotos photos);

}  // namespace retarget::testing
