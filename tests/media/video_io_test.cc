// The frame-exact video path through the real binary (`retarget transcode`: decode ->
// encode through the runner) on tiny clips made at test time: frame count, pts, rate,
// audio, orientation against `ffmpeg -autorotate`, and the error cases' message, exit code
// and what is left on disk.
#include <signal.h>
#include <sys/wait.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <fstream>
#include <thread>

#include "tests/testing/helpers.h"

namespace retarget {
using namespace testing;

namespace {

// Tolerances.
constexpr double kPtsToleranceS = 1e-4;  // output times vs input times
// Mean |diff| of 8-bit values after one more x264 pass and a 4:2:0 -> BGR -> 4:2:0 round
// trip of a saturated test pattern (ffmpeg itself, converting through BGR, is as far off).
constexpr double kPixelTolerance = 5.0;
constexpr double kWrongOrientation = 20.0;  // what a misrotated testsrc2 frame differs by

const std::vector<std::string> kVideo25 = {"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25"};
const std::vector<std::string> kTone = {"-f", "lavfi", "-i",
                                        "sine=frequency=440:sample_rate=48000"};

std::vector<std::string> Cat(std::vector<std::vector<std::string>> parts) {
  std::vector<std::string> out;
  for (auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Runs transcode quietly on `in` -> `out` with extra arguments.
CommandResult Transcode(const std::string& in, const std::string& out,
                        std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"transcode", "-i", in, "-o", out};
  args.insert(args.end(), extra.begin(), extra.end());
  return RunRetarget(args);
}

void RequireSameTimes(const VideoProbe& in, const VideoProbe& out) {
  REQUIRE(in.frame_times.size() > 0);
  REQUIRE(out.frame_times.size() == in.frame_times.size());
  for (size_t i = 0; i < in.frame_times.size(); ++i) {
    INFO("frame " << i);
    REQUIRE(out.frame_times[i] == Approx(in.frame_times[i]).margin(kPtsToleranceS));
  }
}

double FrameDuration(const VideoProbe& p) {
  return p.frame_times.size() > 1
             ? (p.frame_times.back() - p.frame_times.front()) / double(p.frame_times.size() - 1)
             : 0.04;
}

}  // namespace

TEST_CASE("CFR 25 with audio: same frames, times, rate and audio", "[video]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat({kVideo25, kTone, {"-t", "2", "-c:v", "libx264", "-c:a", "aac", "-shortest", in}}));
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const VideoProbe pin = Probe(in), pout = Probe(out);
  RequireSameTimes(pin, pout);
  CHECK(pout.r_frame_rate == "25/1");
  CHECK(pout.avg_frame_rate == pin.avg_frame_rate);
  CHECK(pout.codec == "h264");
  CHECK(pout.pix_fmt == "yuv420p");
  REQUIRE(pout.audio_streams == 1);
  CHECK(pout.audio_codecs[0] == "aac");
  CHECK(pout.audio_durations[0] == Approx(pin.audio_durations[0]).margin(FrameDuration(pin)));
  CHECK(r.err.find("50 frames") != std::string::npos);
  CHECK(dir.List() == std::vector<std::string>{"in.mp4", "out.mp4"});
}

TEST_CASE("30000/1001 stays 30000/1001, frame for frame", "[video][row5]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat({{"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=30000/1001"},
              kTone,
              {"-t", "1.5", "-c:v", "libx264", "-c:a", "aac", "-shortest", in}}));
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const VideoProbe pin = Probe(in), pout = Probe(out);
  CHECK(pin.r_frame_rate == "30000/1001");
  CHECK(pout.r_frame_rate == "30000/1001");
  CHECK(pout.avg_frame_rate == "30000/1001");
  RequireSameTimes(pin, pout);
  REQUIRE(pout.audio_streams == 1);
  CHECK(pout.audio_durations[0] == Approx(pin.audio_durations[0]).margin(FrameDuration(pin)));
}

TEST_CASE("Variable frame rate stays variable: same count, same times", "[video][row5]") {
  TempDir dir;
  const std::string in = dir / "vfr.mp4", out = dir / "out.mp4";
  // Irregular gaps: keep frames 0-9, then every third.
  Ffmpeg(Cat({{"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=30", "-t", "3", "-vf",
               "select='lt(n\\,10)+not(mod(n\\,3))'", "-fps_mode", "vfr", "-c:v", "libx264", in}}));
  const VideoProbe pin = Probe(in);
  REQUIRE(pin.frame_times.size() > 20);
  REQUIRE(pin.frame_times[11] - pin.frame_times[10] >
          1.5 * (pin.frame_times[1] - pin.frame_times[0]));
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  RequireSameTimes(pin, Probe(out));
}

TEST_CASE("Rotated input comes out upright, agreeing with ffmpeg -autorotate", "[video][row6]") {
  TempDir dir;
  const std::string plain = dir / "plain.mp4";
  Ffmpeg(Cat({{"-f", "lavfi", "-i", "testsrc2=size=160x96:rate=25", "-t", "0.4", "-c:v", "libx264",
               "-crf", "10", plain}}));
  for (int rotation : {90, 180, 270}) {
    INFO("rotation " << rotation);
    const std::string in = dir / ("rot" + std::to_string(rotation) + ".mp4");
    const std::string out = dir / ("out" + std::to_string(rotation) + ".mp4");
    Ffmpeg(
        {"-i", plain, "-c", "copy", "-metadata:s:v:0", "rotate=" + std::to_string(rotation), in});
    REQUIRE_FALSE(Probe(in).rotation.empty());
    const CommandResult r = Transcode(in, out, {"--set", "encode.crf=10"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const VideoProbe pout = Probe(out);
    CHECK(pout.rotation.empty());  // pixels rotated, matrix dropped: never both
    const bool quarter = rotation != 180;
    CHECK(pout.width == (quarter ? 96 : 160));
    CHECK(pout.height == (quarter ? 160 : 96));
    const auto expected = DecodeWithFfmpeg(in, 1);
    const auto got = DecodeWithFfmpeg(out, 1);
    REQUIRE(expected.size() == 1);
    REQUIRE(got.size() == 1);
    CHECK(MeanAbsDiff(expected[0], got[0]) < kPixelTolerance);
    if (rotation == 180) {  // the test itself must be able to tell orientations apart
      cv::Mat flipped;
      cv::flip(expected[0], flipped, -1);
      CHECK(MeanAbsDiff(flipped, got[0]) > kWrongOrientation);
    }
  }
}

TEST_CASE("Odd sizes are made even for yuv420p, and said so", "[video][row15]") {
  TempDir dir;
  const std::string in = dir / "odd.mkv", out = dir / "out.mp4";
  Ffmpeg(Cat({kVideo25, {"-t", "0.4", "-vf", "scale=161:121", "-c:v", "ffv1", in}}));
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("odd frame size 161x121: the output is 160x120") != std::string::npos);
  const VideoProbe pout = Probe(out);
  CHECK(pout.width == 160);
  CHECK(pout.height == 120);
  RequireSameTimes(Probe(in), pout);
}

TEST_CASE("10-bit 4:2:2 and full-range inputs decode to the right colours", "[video][row15]") {
  TempDir dir;
  struct Case {
    std::string name;
    std::vector<std::string> encode;
    bool full_range;
  };
  const std::vector<Case> cases = {
      {"p10.mkv", {"-pix_fmt", "yuv422p10le", "-c:v", "ffv1"}, false},
      {"full.mkv",
       {"-vf", "scale=out_range=full", "-pix_fmt", "yuv420p", "-color_range", "pc", "-c:v", "ffv1"},
       true},
      {"bt709.mp4",
       {"-vf", "scale=out_color_matrix=bt709", "-colorspace", "bt709", "-c:v", "libx264", "-crf",
        "8"},
       false},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const std::string in = dir / c.name, out = dir / (c.name + ".out.mp4");
    Ffmpeg(
        Cat({{"-f", "lavfi", "-i", "testsrc2=size=160x120:rate=25", "-t", "0.2"}, c.encode, {in}}));
    const CommandResult r = Transcode(in, out, {"--set", "encode.crf=8"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const VideoProbe pin = Probe(in), pout = Probe(out);
    RequireSameTimes(pin, pout);
    // Limited range is what x264 writes untagged when the input says nothing, as FFmpeg does.
    CHECK((pout.color_range == "pc") == c.full_range);
    CHECK((pin.color_range == "pc") == c.full_range);
    if (pin.color_space != "unknown") CHECK(pout.color_space == pin.color_space);
    const auto expected = DecodeWithFfmpeg(in, 1), got = DecodeWithFfmpeg(out, 1);
    REQUIRE(got.size() == 1);
    CHECK(MeanAbsDiff(expected[0], got[0]) < kPixelTolerance);
  }
}

TEST_CASE("Audio: none, two tracks, a codec MP4 cannot hold, a start offset", "[video][row7]") {
  TempDir dir;
  SECTION("no audio: video only") {
    const std::string in = dir / "mute.mp4", out = dir / "out.mp4";
    Ffmpeg(Cat({kVideo25, {"-t", "0.5", "-c:v", "libx264", in}}));
    const CommandResult r = Transcode(in, out);
    REQUIRE(r.exit_code == 0);
    CHECK(Probe(out).audio_streams == 0);
  }
  SECTION("two audio tracks are both copied") {
    const std::string in = dir / "two.mp4", out = dir / "out.mp4";
    Ffmpeg(Cat({kVideo25,
                kTone,
                {"-f", "lavfi", "-i", "sine=frequency=880:sample_rate=44100"},
                {"-map", "0", "-map", "1", "-map", "2", "-t", "1", "-c:v", "libx264", "-c:a", "aac",
                 in}}));
    const CommandResult r = Transcode(in, out);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const VideoProbe pout = Probe(out);
    REQUIRE(pout.audio_streams == 2);
    CHECK(r.err.find("2 audio streams: aac copied, aac copied") != std::string::npos);
  }
  SECTION("PCM into MP4 is re-encoded to AAC with its duration kept") {
    const std::string in = dir / "pcm.mkv", out = dir / "out.mp4";
    Ffmpeg(Cat({kVideo25, kTone, {"-t", "1.2", "-c:v", "libx264", "-c:a", "pcm_s16le", in}}));
    const CommandResult r = Transcode(in, out);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const VideoProbe pin = Probe(in), pout = Probe(out);
    REQUIRE(pout.audio_streams == 1);
    CHECK(pout.audio_codecs[0] == "aac");
    CHECK(r.err.find("pcm_s16le re-encoded to AAC") != std::string::npos);
    RequireSameTimes(pin, pout);
    CHECK(pout.audio_durations[0] == Approx(1.2).margin(0.04));
  }
  SECTION("audio starting at +0.5 s keeps its offset") {
    const std::string in = dir / "late.mp4", out = dir / "out.mp4";
    Ffmpeg(Cat({kVideo25,
                {"-itsoffset", "0.5"},
                kTone,
                {"-t", "2", "-c:v", "libx264", "-c:a", "aac", in}}));
    const VideoProbe pin = Probe(in);
    REQUIRE(pin.audio_starts[0] - pin.video_start == Approx(0.5).margin(0.03));
    const CommandResult r = Transcode(in, out);
    REQUIRE(r.exit_code == 0);
    const VideoProbe pout = Probe(out);
    REQUIRE(pout.audio_streams == 1);
    CHECK(pout.audio_starts[0] - pout.video_start ==
          Approx(pin.audio_starts[0] - pin.video_start).margin(0.001));
    RequireSameTimes(pin, pout);
  }
}

TEST_CASE("Raw H.264 without timestamps gets them from the rate", "[video][row8]") {
  TempDir dir;
  const std::string in = dir / "raw.h264", out = dir / "out.mp4";
  Ffmpeg(Cat({kVideo25, {"-t", "1", "-c:v", "libx264", "-bsf:v", "h264_mp4toannexb", in}}));
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const VideoProbe pout = Probe(out);
  REQUIRE(pout.frame_times.size() == 25);
  for (size_t i = 1; i < pout.frame_times.size(); ++i)
    CHECK(pout.frame_times[i] - pout.frame_times[i - 1] == Approx(0.04).margin(1e-3));
}

TEST_CASE("Bit errors are concealed and the frame count is kept", "[video][row3]") {
  TempDir dir;
  const std::string in = dir / "damaged.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat({{"-f", "lavfi", "-i", "testsrc2=size=320x240:rate=25"},
              {"-t", "4", "-c:v", "libx264", "-g", "25", in}}));
  const size_t frames = Probe(in).frame_times.size();
  DamageFile(in, 0.3, 0.7, 1500, 12);
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("damaged frames were concealed") != std::string::npos);
  CHECK(Probe(out).frame_times.size() == frames);
  // Strict mode makes the first error fatal and leaves nothing.
  const CommandResult strict = Transcode(in, dir / "strict.mp4", {"--set", "decode.strict=true"});
  CHECK(strict.exit_code == 1);
  CHECK(strict.err.find("decode.strict") != std::string::npos);
  CHECK(dir.List() == std::vector<std::string>{"damaged.mp4", "out.mp4"});
}

TEST_CASE("A truncated MP4 fails clearly and leaves nothing", "[video][bad_input][row2]") {
  TempDir dir;
  const std::string in = dir / "cut.mp4";
  Ffmpeg(Cat({kVideo25, kTone, {"-t", "2", "-c:v", "libx264", "-c:a", "aac", in}}));
  TruncateFile(in, 0.5);
  const CommandResult r = Transcode(in, dir / "out.mp4");
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("cut.mp4: truncated or unfinished file") != std::string::npos);
  CHECK(dir.List() == std::vector<std::string>{"cut.mp4"});
}

TEST_CASE("A truncated fragmented MP4 gives every decodable frame and a warning",
          "[video][bad_input][row4]") {
  TempDir dir;
  const std::string in = dir / "frag.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat(
      {kVideo25,
       {"-t", "4", "-c:v", "libx264", "-g", "10", "-movflags", "frag_keyframe+empty_moov", in}}));
  TruncateFile(in, 0.6);
  const CommandResult r = Transcode(in, out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("input ended early") != std::string::npos);
  const size_t got = Probe(out).frame_times.size();
  CHECK(got > 40);
  CHECK(got < 100);
}

TEST_CASE("Missing, empty and non-media inputs fail before any work", "[video][bad_input][row1]") {
  TempDir dir;
  std::ofstream(dir / "notes.mp4") << "this is not a video\n";
  std::ofstream(dir / "empty.mp4");
  struct Case {
    std::string input, message;
  };
  for (const Case& c : {Case{dir / "missing.mp4", "missing.mp4: no such file"},
                        Case{dir / "empty.mp4", "empty.mp4: empty file"},
                        Case{dir / "notes.mp4", "notes.mp4: not a media file FFmpeg can read"}}) {
    INFO(c.input);
    const CommandResult r = Transcode(c.input, dir / "out.mp4");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find(c.message) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);  // one line
  }
  CHECK(dir.List() == std::vector<std::string>{"empty.mp4", "notes.mp4"});
}

TEST_CASE("Existing outputs are kept unless --overwrite, and bad configuration is exit 2",
          "[video][bad_input][row16]") {
  TempDir dir;
  const std::string in = dir / "in.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat({kVideo25, {"-t", "0.4", "-c:v", "libx264", in}}));
  std::ofstream(out) << "precious";
  CommandResult r = Transcode(in, out);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("already exists (use --overwrite to replace it)") != std::string::npos);
  CHECK(fs::file_size(out) == 8);
  r = Transcode(in, out, {"--set", "encode.crff=20", "--overwrite"});
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("encode.crff: unknown key (did you mean 'crf'?)") != std::string::npos);
  CHECK(fs::file_size(out) == 8);
  r = Transcode(in, out, {"--overwrite"});
  CHECK(r.exit_code == 0);
  CHECK(Probe(out).frame_times.size() == 10);
  r = Transcode(in, dir / "no/such/folder/out.mp4");
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("does not exist") != std::string::npos);
  r = Transcode(in, dir / "out.avi2");
  CHECK(r.exit_code == 1);
  r = Transcode(in, dir / "lossless.mp4", {"--set", "encode.codec=ffv1"});
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("cannot hold ffv1 (use .mkv)") != std::string::npos);
  CHECK(dir.List() == std::vector<std::string>{"in.mp4", "out.mp4"});
  r = RunRetarget({"transcode", "--nonsense"});
  CHECK(r.exit_code == 2);
}

TEST_CASE("SIGINT mid-run removes the partial output and keeps the old one",
          "[video][bad_input][row16]") {
  TempDir dir;
  const std::string in = dir / "long.mp4", out = dir / "out.mp4";
  Ffmpeg(Cat({{"-f", "lavfi", "-i", "testsrc2=size=640x480:rate=25"},
              {"-t", "20", "-c:v", "libx264", "-preset", "ultrafast", in}}));
  std::ofstream(out) << "precious";
  const std::string binary = RetargetBinary();
  std::vector<std::string> argv{binary, "-q", "transcode",   "-i",    in,
                                "-o",   out,  "--overwrite", "--set", "encode.preset=slow"};
  const pid_t pid = SpawnWhenWriting(argv, dir);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(dir.List() == std::vector<std::string>{"long.mp4", "out.mp4"});
  CHECK(fs::file_size(out) == 8);
}

TEST_CASE("An RGB input through the whole job, lossless out: the face lands in its own format",
          "[video][row15]") {
  // A lossless output takes the RGB input's frames as they are and converts only the face's
  // rectangle into them: packed BGR, not the planes of yuv420p.
  TempDir dir;
  const std::string example = SourceDir() + "/examples";
  const std::string rgb = dir / "rgb.mkv", yuv = dir / "yuv.mkv";
  Ffmpeg({"-i", example + "/reference.mp4", "-frames:v", "12", "-pix_fmt", "bgr0", "-c:v", "ffv1",
          rgb});
  Ffmpeg({"-i", rgb, "-pix_fmt", "yuv444p", "-c:v", "ffv1", yuv});
  for (const std::string& in : {rgb, yuv}) {
    const CommandResult r = RunRetarget({"-q", "--input", in, "--rig", example + "/subject", "-o",
                                         in + ".out.mkv", "--set", "encode.codec=ffv1"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  const auto from_rgb = DecodeWithFfmpeg(rgb + ".out.mkv"),
             from_yuv = DecodeWithFfmpeg(yuv + ".out.mkv");
  REQUIRE(from_rgb.size() == 12);
  REQUIRE(from_yuv.size() == 12);
  // The two inputs differ only by rounding, and so do the two outputs.
  for (size_t i = 0; i < from_rgb.size(); ++i) {
    INFO("frame " << i);
    CHECK(MeanAbsDiff(from_rgb[i], from_yuv[i]) < kPixelTolerance);
  }
}

}  // namespace retarget
