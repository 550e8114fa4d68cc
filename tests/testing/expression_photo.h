// A real photo given an expression it does not show, for rigs of real faces with more than
// one expression (the research photos are one expression each): the face warped along its
// mesh by the synthetic generator's expression (mapped into the photo by the similarity of
// the mean face onto its points), the mouth's inside painted (teeth and shadow) for "open".
// Not a real smile, but a real face's texture, which is what the rigs of the benchmarks need.
#pragma once

#include <string>

#include "tests/testing/test_photos.h"

namespace retarget::testing {

// `expression`: "smile" or "open" (test_photos' ExpressionFace names); "neutral" returns the
// photo as it is.
TestPhoto WithExpression(const TestPhoto& photo, const std::string& expression);

// A rig folder of one real photo: each of `expressions` ("neutral", "smile", "open") as the
// photo warped to it and, `with_mirrors`, that image's mirror (two poses each). Returns the
// folder.
std::string WritePhotoExpressionRig(const std::string& folder, const std::string& photo,
                                    const std::vector<std::string>& expressions,
                                    bool with_mirrors = true);

}  // namespace retarget::testing
