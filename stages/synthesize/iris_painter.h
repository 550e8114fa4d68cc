// The subject's irises follow the performer's gaze. Each rig photo's irises are found
// (face/iris.h) and taken out of the texture, the white filled in across where they were;
// each frame the irises of the photos the face is textured from, mixed by their weights (so
// that the iris changes with the blend as smoothly as the rest of the face), are drawn again
// where the gaze puts them, as much under the lids as the drawn lids cover them (a blink
// covers them whole), so the photos' own irises leave no ghost.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <vector>

#include "face/face_layout.h"
#include "face/face_results.h"
#include "stages/synthesize/texture_mapper.h"

namespace retarget {

class IrisPainter {
 public:
  // Finds the irises of `photos` (the layout's eyes) and takes them out of the images (which
  // are copied first: the rig's own stay as they are). `given`: per photo, iris centres the
  // rig gives (NaN: found; empty: none given).
  IrisPainter(std::vector<TexturePhoto>* photos, const FaceLayout& layout,
              const std::vector<std::array<cv::Point2d, 2>>& given = {});
  // Whether any photo showed an iris: without one nothing is taken out or drawn.
  bool active() const { return active_; }

  // Draws the irises into `face` (its bgr over its roi): each eye's at the subject's own
  // place in the eye moved by `shift` (GazeInEye units), placed in the eye of `placement`
  // (frame px, the rig's points: the eye as open as the rig's shape has it) and clipped to the
  // lids of `lids` (as drawn); the sources' irises mixed by their weights.
  void Paint(SynthesizedFace* face, const Points& lids, const Points& placement, cv::Point2d shift,
             const std::vector<BlendSource>& sources) const;

 private:
  struct PhotoIris {
    bool found = false;
    cv::Mat sprite;            // BGRA, the iris and pupil, centred, lids' cover filled
    double sprite_radius = 0;  // px in the sprite
  };
  FaceLayout layout_;
  std::vector<std::array<PhotoIris, 2>> photos_;  // per photo, per eye
  std::array<cv::Point2d, 2> rest_;               // per eye: where the subject looks ahead
  double radius_share_ = 0;  // the irises' radius over the eye's width, one for every photo
  bool active_ = false;
};

}  // namespace retarget
