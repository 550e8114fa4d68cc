// Small helpers for FFmpeg's libav*: error text, owning pointers, and an MP4 box scan.
#pragma once

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/frame.h>
#include <libswresample/swresample.h>
#include <libswscale/swscale.h>
}

#include <array>
#include <memory>
#include <string>

namespace retarget::av {

// av_strerror as a string, e.g. "Invalid data found when processing input".
std::string ErrorText(int errnum);

// Throws RunError "<what>: <ErrorText(errnum)>" when errnum < 0; returns errnum otherwise.
int Check(int errnum, const std::string& what);

struct FormatInputDeleter {
  void operator()(AVFormatContext* c) const { avformat_close_input(&c); }
};
struct CodecContextDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* c) const { sws_freeContext(c); }
};
struct SwrDeleter {
  void operator()(SwrContext* c) const { swr_free(&c); }
};
using InputPtr = std::unique_ptr<AVFormatContext, FormatInputDeleter>;
using CodecPtr = std::unique_ptr<AVCodecContext, CodecContextDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;
using SwsPtr = std::unique_ptr<SwsContext, SwsDeleter>;
using SwrPtr = std::unique_ptr<SwrContext, SwrDeleter>;

// Where pixel (x, y) starts in each plane of a picture of `format` (x, y on its chroma grid),
// planar or packed, subsampled or not; null for the planes it does not have.
std::array<uint8_t*, 4> PlanesAt(int format, uint8_t* const data[], const int linesize[], int x,
                                 int y);

FramePtr NewFrame();
PacketPtr NewPacket();

// Opens `path` for reading and reads its stream info; RunError naming the file otherwise.
InputPtr OpenInput(const std::string& path);

// The top-level boxes of an ISO-BMFF (MP4/MOV) file, to tell an unfinished file from a
// damaged one before FFmpeg's "moov atom not found".
struct Mp4Layout {
  bool is_mp4 = false;  // starts with an ftyp box
  bool has_moov = false;
  bool fragmented = false;  // has moof boxes
  bool truncated = false;   // a box runs past the end of the file
  std::string cut_box;      // the box that runs past the end
};
Mp4Layout ScanMp4(const std::string& path);

}  // namespace retarget::av
