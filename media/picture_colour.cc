#include "media/picture_colour.h"

#include <fmt/format.h>

extern "C" {
#include <libavutil/frame.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>

#include "base/error.h"

namespace retarget {
namespace {

bool FullRange(const AVFrame& p) {
  return p.color_range == AVCOL_RANGE_JPEG || p.format == AV_PIX_FMT_YUVJ420P ||
         p.format == AV_PIX_FMT_YUVJ422P || p.format == AV_PIX_FMT_YUVJ444P;
}

}  // namespace

SwsContext* PictureColour::Converter(const AVFrame& p, int width, int height) {
  if (sws_ && width == width_ && height == height_ && p.format == format_ &&
      p.colorspace == matrix_ && int(FullRange(p)) == range_)
    return sws_.get();
  const auto format = static_cast<AVPixelFormat>(p.format);
  sws_.reset(sws_getContext(width, height, format, width, height, AV_PIX_FMT_BGR24, SWS_BILINEAR,
                            nullptr, nullptr, nullptr));
  if (!sws_)
    throw RunError(fmt::format("cannot convert pixel format {}", av_get_pix_fmt_name(format)));
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(format);
  if (!(desc && (desc->flags & AV_PIX_FMT_FLAG_RGB))) {
    const int matrix = p.colorspace == AVCOL_SPC_UNSPECIFIED || p.colorspace == AVCOL_SPC_RGB
                           ? SWS_CS_DEFAULT
                           : p.colorspace;
    sws_setColorspaceDetails(sws_.get(), sws_getCoefficients(matrix), FullRange(p),
                             sws_getCoefficients(SWS_CS_DEFAULT), 1, 0, 1 << 16, 1 << 16);
  }
  width_ = width, height_ = height, format_ = p.format, matrix_ = p.colorspace;
  range_ = FullRange(p);
  return sws_.get();
}

cv::Mat PictureColour::Image(const AVFrame& p) {
  return cv::Mat(p.height + 1, p.width, CV_8UC3).rowRange(0, p.height);
}

cv::Mat PictureColour::Whole(const AVFrame& p) {
  cv::Mat bgr = Image(p);
  uint8_t* dst[4] = {bgr.data, nullptr, nullptr, nullptr};
  int dst_stride[4] = {static_cast<int>(bgr.step), 0, 0, 0};
  sws_scale(Converter(p, p.width, p.height), p.data, p.linesize, 0, p.height, dst, dst_stride);
  return bgr;
}

cv::Rect PictureColour::Part(const AVFrame& p, cv::Rect rect, cv::Mat& bgr) {
  rect &= cv::Rect(0, 0, p.width, p.height);
  if (rect.empty()) return {};
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(static_cast<AVPixelFormat>(p.format));
  if (!desc || !(desc->flags & AV_PIX_FMT_FLAG_PLANAR) ||
      (desc->flags & (AV_PIX_FMT_FLAG_HWACCEL | AV_PIX_FMT_FLAG_BITSTREAM | AV_PIX_FMT_FLAG_PAL))) {
    Whole(p)(rect).copyTo(bgr(rect));  // no planes to start inside
    return rect;
  }
  const int grid_x = 1 << desc->log2_chroma_w, grid_y = 1 << desc->log2_chroma_h;
  int x = rect.x / grid_x * grid_x, y = rect.y / grid_y * grid_y;
  const int w = std::min((rect.br().x - x + 15) / 16 * 16, p.width);
  const int h = std::min((rect.br().y - y + 15) / 16 * 16, p.height);
  // Past the right or bottom edge: moved back in, still on the grid, whole 16 px wide.
  if (x + w > p.width) x = (p.width - w) / grid_x * grid_x;
  if (y + h > p.height) y = (p.height - h) / grid_y * grid_y;
  const cv::Rect part(x, y, std::min(w, p.width - x), std::min(h, p.height - y));
  const auto planes = av::PlanesAt(p.format, p.data, p.linesize, x, y);
  const uint8_t* src[4] = {planes[0], planes[1], planes[2], planes[3]};
  // Into a spare buffer (swscale's SIMD may write past a row's end), then into place.
  cv::Mat converted(part.height + 1, part.width, CV_8UC3);
  uint8_t* dst[4] = {converted.data, nullptr, nullptr, nullptr};
  int dst_stride[4] = {static_cast<int>(converted.step), 0, 0, 0};
  sws_scale(Converter(p, part.width, part.height), src, p.linesize, 0, part.height, dst,
            dst_stride);
  converted(rect - part.tl()).copyTo(bgr(rect));
  return rect;
}

}  // namespace retarget
