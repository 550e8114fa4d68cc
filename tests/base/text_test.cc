#include <catch2/catch.hpp>

#include "base/text.h"
#include "pipeline/progress.h"

namespace retarget {

TEST_CASE("EditDistance counts insertions, deletions and substitutions", "[text]") {
  CHECK(EditDistance("", "") == 0);
  CHECK(EditDistance("crf", "crf") == 0);
  CHECK(EditDistance("crf", "crff") == 1);
  CHECK(EditDistance("kitten", "sitting") == 3);
  CHECK(EditDistance("abc", "") == 3);
}

TEST_CASE("ClosestMatch suggests near misses only", "[text]") {
  const std::vector<std::string> keys{"crf", "preset", "threads", "redetect_every"};
  CHECK(ClosestMatch("crff", keys) == "crf");
  CHECK(ClosestMatch("presett", keys) == "preset");
  CHECK(ClosestMatch("redetect_evrey", keys) == "redetect_every");
  CHECK(ClosestMatch("zzzzzzzz", keys).empty());
  CHECK(DidYouMean("thraeds", keys) == " (did you mean 'threads'?)");
}

TEST_CASE("Progress text shows share, rate and time left", "[text]") {
  CHECK(FormatProgress(120, 250, 4.0) == "frame 120/250   48%  30.0 fps  ETA 0:04");
  CHECK(FormatProgress(10, 0, 1.0) == "frame 10  10.0 fps");
  CHECK(FormatDuration(3725) == "1:02:05");
  CHECK(FormatDuration(65) == "1:05");
}

}  // namespace retarget
