// The commands that work on a rig without a video: render, rig check, rig landmarks.
#pragma once

#include <spdlog/spdlog.h>

#include <optional>
#include <string>
#include <vector>

#include "app/config.h"
#include "face/head_pose.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"
#include "stages/track/landmark_detector.h"

namespace retarget {

// Loads a rig; photos without points get them from dlib's 68-point detector (loaded only
// when one is needed).
Rig LoadRigWithDetector(const std::string& folder, PhotoPixels pixels = PhotoPixels::kKept,
                        DetectorFuture detector = {});

// "smile=0.7,neutral=0.3" -> one weight per rig expression. Expressions not named get 0,
// except that when the named weights do not sum to 1 the first expression not named takes
// the rest; with every expression named they must sum to 1. Empty: the first expression.
// ConfigError naming --expression on a bad name or value.
std::vector<double> ParseExpressionWeights(const std::string& spec,
                                           const std::vector<std::string>& expressions);

struct RenderRequest {
  std::string rig_folder;
  std::optional<HeadAngles> angles;         // angles mode
  std::string reference, reference_points;  // reference mode
  // Of --reference-points and --points-out: 0 or 1; -1: the rig's points_origin.
  int points_origin = -1;
  std::string expression;
  cv::Size size;  // angles mode canvas; 0x0: the rig's median photo size
  std::string output, points_out;
  bool overwrite = false;
  Config config;
};

void RunRender(const RenderRequest& request);

// The rig's and its model's warnings, each naming the rig's folder.
void LogRigWarnings(const Rig& rig, const RigModel& model, spdlog::logger& log);
void RunRigCheck(const std::string& folder, const std::string& preview, bool overwrite);
void RunRigLandmarks(const std::string& folder);

}  // namespace retarget
