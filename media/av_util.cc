#include "media/av_util.h"

#include <fmt/format.h>

extern "C" {
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "base/error.h"

namespace retarget::av {

std::string ErrorText(int errnum) {
  char buffer[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(errnum, buffer, sizeof(buffer));
  return buffer;
}

int Check(int errnum, const std::string& what) {
  if (errnum < 0) throw RunError(what + ": " + ErrorText(errnum));
  return errnum;
}

std::array<uint8_t*, 4> PlanesAt(int format, uint8_t* const data[], const int linesize[], int x,
                                 int y) {
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(static_cast<AVPixelFormat>(format));
  if (!desc) throw RunError(fmt::format("unknown pixel format {}", format));
  std::array<uint8_t*, 4> at{nullptr, nullptr, nullptr, nullptr};
  for (int plane = 0; plane < 4 && data[plane]; ++plane) {
    int step = 0;  // bytes a pixel takes in this plane
    for (int c = 0; c < desc->nb_components; ++c)
      if (desc->comp[c].plane == plane) step = std::max(step, desc->comp[c].step);
    const bool chroma = (plane == 1 || plane == 2) && !(desc->flags & AV_PIX_FMT_FLAG_RGB);
    const int px = chroma ? x >> desc->log2_chroma_w : x;
    const int py = chroma ? y >> desc->log2_chroma_h : y;
    at[plane] = data[plane] + ptrdiff_t(py) * linesize[plane] + ptrdiff_t(px) * step;
  }
  return at;
}

FramePtr NewFrame() {
  FramePtr f(av_frame_alloc());
  if (!f) throw RunError("av_frame_alloc: out of memory");
  return f;
}

PacketPtr NewPacket() {
  PacketPtr p(av_packet_alloc());
  if (!p) throw RunError("av_packet_alloc: out of memory");
  return p;
}

Mp4Layout ScanMp4(const std::string& path) {
  Mp4Layout layout;
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const auto file_size = static_cast<uint64_t>(std::filesystem::file_size(path, ec));
  if (!in || ec) return layout;
  uint64_t offset = 0;
  for (int box = 0; offset + 8 <= file_size && box < 100000; ++box) {
    unsigned char header[16];
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in.read(reinterpret_cast<char*>(header), 8)) break;
    uint64_t size = (uint64_t(header[0]) << 24) | (header[1] << 16) | (header[2] << 8) | header[3];
    const std::string type(reinterpret_cast<char*>(header + 4), 4);
    if (box == 0) {
      if (type != "ftyp") return layout;
      layout.is_mp4 = true;
    }
    if (size == 1) {
      if (!in.read(reinterpret_cast<char*>(header + 8), 8)) break;
      size = 0;
      for (int i = 8; i < 16; ++i) size = (size << 8) | header[i];
    } else if (size == 0) {
      size = file_size - offset;  // extends to the end of the file
    }
    if (size < 8) break;  // malformed: stop scanning, let FFmpeg judge
    if (type == "moov") layout.has_moov = true;
    if (type == "moof") layout.fragmented = true;
    if (offset + size > file_size) {
      layout.truncated = true;
      layout.cut_box = type;
      break;
    }
    offset += size;
  }
  return layout;
}

InputPtr OpenInput(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw RunError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw RunError(path + ": is a folder, not a video");
  if (std::filesystem::file_size(path, ec) == 0 && !ec) throw RunError(path + ": empty file");
  const Mp4Layout layout = ScanMp4(path);
  if (layout.is_mp4 && layout.truncated && !layout.fragmented)
    throw RunError(fmt::format(
        "{}: truncated or unfinished file (the MP4 ends inside its '{}' box{})", path,
        layout.cut_box, layout.has_moov ? "" : "; its index, the moov box, is missing"));
  AVFormatContext* raw = nullptr;
  const int rc = avformat_open_input(&raw, path.c_str(), nullptr, nullptr);
  if (rc < 0) {
    if (layout.is_mp4 && !layout.has_moov && !layout.fragmented)
      throw RunError(path +
                     ": truncated or unfinished file (the MP4 index, the moov box, is "
                     "missing)");
    if (rc == AVERROR_INVALIDDATA)
      throw RunError(path + ": not a media file FFmpeg can read (" + ErrorText(rc) + ")");
    throw RunError(path + ": cannot open: " + ErrorText(rc));
  }
  InputPtr input(raw);
  const int info = avformat_find_stream_info(input.get(), nullptr);
  if (info < 0) throw RunError(path + ": cannot read stream information: " + ErrorText(info));
  return input;
}

}  // namespace retarget::av
