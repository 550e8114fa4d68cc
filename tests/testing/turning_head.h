// The generated head (face_generator.h) turning smoothly from the front to a given yaw or
// pitch and back, twice over the clip, drifting across a 1280x720 frame, with sensor noise:
// frames and their true points, for large-pose tracking tests and benchmarks. With a second
// person, another generated face stands at the frame's right edge, partly out of it, facing
// the camera: the track must stay on the turning head. Starting turned, the clip begins at
// the given angle and turns to the front and back: a face the detector cannot find at first.
#pragma once

#include <opencv2/core.hpp>

#include <string>

#include "stages/rig/pts_io.h"
#include "tests/testing/face_generator.h"

namespace retarget::testing {

class TurningHead {
 public:
  // `spec`: "yaw=D" or "pitch=D" (degrees).
  TurningHead(const std::string& spec, int frames, bool second_person = false,
              bool starts_turned = false);
  // Frame t (BGR) and its true points.
  cv::Mat Frame(int t, Points* truth) const;
  std::string Name() const;

 private:
  int frames_;
  bool pitch_ = false;
  double degrees_ = 0;
  bool second_person_ = false;
  bool starts_turned_ = false;
  FaceGenerator generator_{7};
};

}  // namespace retarget::testing
