// The head's orientation for the subject's points (paper section 4.1): the rig's 3-D rigid
// shape at the frame's expression mix aligned to them by a scaled orthographic camera, and
// each point's depth. Used for the blending weights, culling and depth order.
#pragma once

#include <vector>

#include "face/face_results.h"
#include "stages/rig/rig.h"
#include "stages/rig/rig_model.h"

namespace retarget {

// Not ok when the rigid points are degenerate.
Orientation OrientHead(const Rig& rig, const RigModel& model, const Points& points,
                       const std::vector<double>& expression_weights);

}  // namespace retarget
