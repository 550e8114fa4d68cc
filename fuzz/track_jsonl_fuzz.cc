// The --track-file JSON lines reader: frame by frame through OpenTrack, as the job reads it,
// and each line on its own.
#include <sstream>

#include "fuzz/fuzz_util.h"
#include "stages/track/track_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace retarget;
  const std::string path = fuzz::WriteInput(data, size, "track.jsonl");
  fuzz::Expect([&] {
    const auto reader = OpenTrack(path);
    for (int64_t frame = 0; frame < 64; ++frame)
      if (auto face = reader->ForFrame(frame)) {
        // A parsed face formats to a line that parses to the same points.
        const TrackedFace again = ParseTrackLine(FormatTrackLine(*face), "again");
        if (again.points.size() != face->points.size()) std::abort();
      }
  });
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(lines, line);)
    fuzz::Expect([&] { ParseTrackLine(line, "line"); });
  return 0;
}
