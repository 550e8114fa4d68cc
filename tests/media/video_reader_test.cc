// VideoReader and VideoWriter directly: lossless round trip and pixel agreement with ffmpeg.
#include <catch2/catch.hpp>
extern "C" {
#include <libavutil/frame.h>
}

#include <opencv2/imgproc.hpp>

#include <array>

#include "media/picture_colour.h"
#include "media/video_reader.h"
#include "media/video_writer.h"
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

TEST_CASE("A skimming first pass gives every frame, pictures only of those wanted",
          "[video][reader]") {
  TempDir dir;
  const std::string in = dir / "in.mp4";
  Ffmpeg(
      {"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.4", "-c:v", "libx264", in});
  const auto expected = DecodeWithFfmpeg(in);
  VideoReaderOptions skim;
  skim.skim = true;
  skim.picture_wanted = [](int64_t f, int64_t) { return f % 3 == 0; };
  VideoReader reader(in, skim);
  DecodedFrame frame;
  size_t n = 0;
  while (reader.Read(&frame)) {
    REQUIRE(n < expected.size());
    if (n % 3 == 0) {
      REQUIRE(!frame.bgr.empty());
      CHECK(MeanAbsDiff(frame.bgr, expected[n]) < 3.0);  // without deblocking: close, not equal
    } else {
      CHECK(frame.bgr.empty());
    }
    ++n;
  }
  CHECK(n == expected.size());
}

TEST_CASE("FFV1 output round-trips the frames bit for bit", "[video][reader]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mkv";
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=96x64:rate=30000/1001", "-t", "0.3", "-c:v",
          "libx264", in});
  std::vector<cv::Mat> originals;
  std::vector<int64_t> pts;
  {
    VideoReaderOptions keep;
    keep.keep_source = true;
    VideoReader reader(in, keep);
    VideoWriterOptions options;
    options.codec = VideoCodec::kFfv1;
    VideoWriter writer(out, out, reader.info(), options, [](const std::string&) {});
    DecodedFrame frame;
    while (reader.Read(&frame)) {
      originals.push_back(frame.bgr.clone());
      pts.push_back(frame.pts);
      // The decoded yuv420p picture is not in FFV1's format (BGR): the encoder takes bgr.
      REQUIRE(frame.source);
      writer.Write(frame.bgr, frame.pts, frame.duration, frame.source.get(), {});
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

namespace {
// One plane of a yuv420p picture as a matrix (shared, not copied).
cv::Mat Plane(const AVFrame* f, int i) {
  const int w = i ? (f->width + 1) / 2 : f->width, h = i ? (f->height + 1) / 2 : f->height;
  return cv::Mat(h, w, CV_8U, f->data[i], size_t(f->linesize[i]));
}
}  // namespace

TEST_CASE("A part of a picture converts to the colours the whole does", "[video][reader]") {
  TempDir dir;
  for (const char* format : {"yuv420p", "yuv444p", "nv12", "yuv420p10le"}) {
    INFO(format);
    const std::string in = dir / (std::string(format) + ".mkv");
    Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=200x150:rate=25", "-t", "0.08", "-c:v", "ffv1",
            "-pix_fmt", format, in});
    VideoReaderOptions keep;
    keep.keep_source = true;
    VideoReader reader(in, keep);
    DecodedFrame frame;
    REQUIRE(reader.Read(&frame));
    REQUIRE(frame.source);
    PictureColour colour;
    const cv::Mat whole = colour.Whole(*frame.source).clone();
    // Odd corners, sizes that are not whole 16 px, against every edge, and the whole.
    for (const cv::Rect rect :
         {cv::Rect(37, 29, 41, 33), cv::Rect(0, 0, 17, 9), cv::Rect(150, 101, 50, 49),
          cv::Rect(191, 3, 9, 140), cv::Rect(0, 0, 200, 150)}) {
      INFO(rect);
      cv::Mat part(150, 200, CV_8UC3, cv::Scalar(1, 2, 3));
      CHECK(colour.Part(*frame.source, rect, part) == rect);
      CHECK(cv::norm(part(rect), whole(rect), cv::NORM_INF) == 0);
      // Nothing outside it is written.
      cv::Mat outside = part.clone();
      outside(rect).setTo(cv::Scalar(1, 2, 3));
      CHECK(cv::norm(outside, cv::Mat(150, 200, CV_8UC3, cv::Scalar(1, 2, 3)), cv::NORM_INF) == 0);
    }
  }
}

TEST_CASE("The encoder takes the decoded picture as it is outside what was drawn",
          "[video][reader]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mp4";
  Ffmpeg({"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.4", "-c:v", "libx264",
          "-pix_fmt", "yuv420p", in});
  // What is drawn, and what the encoder converts for it: from even corners, the size
  // rounded up to 16 px (ConvertRect).
  const cv::Rect drawn(37, 29, 41, 33), converted(36, 28, 48, 48);
  VideoReaderOptions keep;
  keep.keep_source = true;
  std::vector<std::array<cv::Mat, 3>> sources;
  {
    VideoReader reader(in, keep);
    VideoWriterOptions options;
    options.crf = 0;  // lossless: what the encoder was given comes back
    VideoWriter writer(out, out, reader.info(), options, [](const std::string&) {});
    DecodedFrame frame;
    while (reader.Read(&frame)) {
      REQUIRE(frame.source);
      sources.push_back({Plane(frame.source.get(), 0).clone(), Plane(frame.source.get(), 1).clone(),
                         Plane(frame.source.get(), 2).clone()});
      frame.bgr(drawn).setTo(cv::Scalar(0, 0, 255));
      writer.Write(frame.bgr, frame.pts, frame.duration, frame.source.get(), drawn);
    }
    writer.Finish();
  }
  REQUIRE(sources.size() == 10);
  VideoReader back(out, keep);
  DecodedFrame frame;
  size_t n = 0;
  while (back.Read(&frame)) {
    INFO("frame " << n);
    REQUIRE(n < sources.size());
    REQUIRE(frame.source);
    for (int i = 0; i < 3; ++i) {
      const int s = i ? 2 : 1;  // chroma is half size
      const cv::Rect inside(converted.x / s, converted.y / s, converted.width / s,
                            converted.height / s);
      cv::Mat got = Plane(frame.source.get(), i).clone(), want = sources[n][i].clone();
      got(inside).setTo(0);
      want(inside).setTo(0);
      CHECK(cv::norm(got, want, cv::NORM_INF) == 0);  // outside: the decoded picture exactly
    }
    // Inside: what was drawn, away from its edge (4:2:0 chroma mixes the edge with what
    // is beside it).
    const cv::Rect interior(drawn.x + 2, drawn.y + 2, drawn.width - 4, drawn.height - 4);
    CHECK(MeanAbsDiff(frame.bgr(interior),
                      cv::Mat(interior.size(), CV_8UC3, cv::Scalar(0, 0, 255))) < 3.0);
    ++n;
  }
  CHECK(n == sources.size());
}

}  // namespace retarget
