// Plain value types describing a video stream, shared by the decoder, the encoder and the
// pipeline. No dependencies beyond the standard library.
#pragma once

#include <cstdint>
#include <string>

namespace retarget {

struct Rational {
  int num = 0;
  int den = 1;
  double value() const { return den ? static_cast<double>(num) / den : 0.0; }
  bool valid() const { return num > 0 && den > 0; }
  bool operator==(const Rational&) const = default;
};

// Colour description of the source, written through to the output (values are FFmpeg's
// AVColor* enumerations; 2 = unspecified).
struct ColorTags {
  int range = 0;      // AVColorRange: 0 unspecified, 1 limited (tv), 2 full (pc)
  int matrix = 2;     // AVColorSpace
  int primaries = 2;  // AVColorPrimaries
  int transfer = 2;   // AVColorTransferCharacteristic
};

// What the decoder tells the rest of the pipeline about the video it will deliver.
struct StreamInfo {
  std::string path;  // the input file
  int width = 0;     // of the delivered (upright) frames
  int height = 0;
  Rational time_base;            // of every Frame::pts
  Rational frame_rate;           // average rate as the container states it (may be 0/1)
  Rational sample_aspect{1, 1};  // of the delivered frames
  int rotation_deg = 0;          // display rotation that was applied to the pixels
  int64_t frames_expected = 0;   // from the container, 0 when unknown
  double duration_s = 0;         // from the container, 0 when unknown
  int64_t start_pts = 0;         // first pts, in time_base
  ColorTags color;
  std::string codec;      // e.g. "h264"
  std::string container;  // FFmpeg's demuxer, e.g. "mov,mp4,m4a,3gp,3g2,mj2"
};

}  // namespace retarget
