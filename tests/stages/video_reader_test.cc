// VideoReader and VideoWriter directly: lossless round trip and pixel agreement with ffmpeg.
#include <catch2/catch.hpp>

#include "stages/decode/video_reader.h"
#include "stages/encode/video_writer.h"
#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

TEST_CASE("The reader's pixels agree with ffmpeg's decode", "[video][reader]") {
  TempDir dir;
  const std::string plain = dir / "plain.mp4", in = dir / "in.mp4";
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.2", "-c:v", "libx264",
          plain});
  Ffmpeg({"-i", plain, "-c", "copy", "-metadata:s:v:0", "rotate=270", in});
  VideoReader reader(in, {});
  CHECK(reader.info().width == 120);
  CHECK(reader.info().height == 160);
  // "rotate=270" metadata stores a display matrix that FFmpeg undoes with a clockwise turn.
  CHECK(reader.info().rotation_deg == 90);
  const auto expected = DecodeWithFfmpeg(in);
  DecodedFrame frame;
  size_t n = 0;
  while (reader.Read(&frame)) {
    REQUIRE(n < expected.size());
    CHECK(MeanAbsDiff(frame.bgr, expected[n]) < 1.5);  // same swscale, other filter defaults
    ++n;
  }
  CHECK(n == expected.size());
  CHECK(reader.stats().corrupt == 0);
}

TEST_CASE("FFV1 output round-trips the frames bit for bit", "[video][reader]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mkv";
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=96x64:rate=30000/1001", "-t", "0.3", "-c:v",
          "libx264", in});
  std::vector<cv::Mat> originals;
  std::vector<int64_t> pts;
  {
    VideoReader reader(in, {});
    VideoWriterOptions options;
    options.codec = VideoCodec::kFfv1;
    VideoWriter writer(out, out, reader.info(), options, [](const std::string&) {});
    DecodedFrame frame;
    while (reader.Read(&frame)) {
      originals.push_back(frame.bgr.clone());
      pts.push_back(frame.pts);
      writer.Write(frame.bgr, frame.pts, frame.duration);
    }
    writer.Finish();
  }
  VideoReader back(out, {});
  CHECK(back.info().frame_rate == Rational{30000, 1001});
  DecodedFrame frame;
  size_t n = 0;
  while (back.Read(&frame)) {
    REQUIRE(n < originals.size());
    CHECK(cv::norm(frame.bgr, originals[n], cv::NORM_INF) == 0);
    ++n;
  }
  CHECK(n == originals.size());
}

}  // namespace retarget
