// The decoded picture a frame's image was converted from, as a frame slot (pipeline/frame.h)
// the decode source puts: the encoder takes its pixels unchanged outside `changed`, which
// spares converting the whole frame back and the rounding of a round trip. A stage that
// draws into the frame's image adds what it drew to `changed`.
//
// A source may convert the colours on demand: the image is then the frame's size, but holds
// the picture's colours only in `converted`, and a stage that looks at pixels asks for the
// part it looks at (ColourIn). A frame's other pixels are never converted at all.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <vector>

#include "media/picture_colour.h"

struct AVFrame;  // libav's

namespace retarget {

struct DecodedPicture {
  static constexpr const char* kSlot = "decoded picture";
  std::shared_ptr<const AVFrame> picture;  // as decoded: not turned or resized
  cv::Rect changed;                        // what the stages drew into the image
  bool on_demand = false;                  // the image holds colours only in `converted`
  cv::Rect converted;
};

// Adds `drawn` to what the frame's stages changed, when the frame has a decoded picture.
template <class FrameT>
void MarkChanged(FrameT& frame, const cv::Rect& drawn) {
  if (auto* decoded = frame.template Find<DecodedPicture>()) decoded->changed |= drawn;
}

// Makes the frame's image hold the picture's colours over `rect` (`colour` converts them
// where a source converts on demand; otherwise they are there already). What was converted
// before is left as it is: a stage may have drawn into it.
template <class FrameT>
void ColourIn(FrameT& frame, const cv::Rect& rect, PictureColour& colour) {
  auto* decoded = frame.template Find<DecodedPicture>();
  if (!decoded || !decoded->on_demand) return;
  const cv::Rect wanted = rect & cv::Rect(0, 0, frame.image.cols, frame.image.rows);
  const cv::Rect had = decoded->converted;
  if (wanted.empty() || (had & wanted) == wanted) return;
  // The box around what is there and what is wanted, less what is there: up to four bands.
  const cv::Rect all = had.empty() ? wanted : (had | wanted);
  std::vector<cv::Rect> bands = {all};
  if (!had.empty())
    bands = {cv::Rect(all.x, all.y, all.width, had.y - all.y),
             cv::Rect(all.x, had.br().y, all.width, all.br().y - had.br().y),
             cv::Rect(all.x, had.y, had.x - all.x, had.height),
             cv::Rect(had.br().x, had.y, all.br().x - had.br().x, had.height)};
  for (const cv::Rect& band : bands)
    if (!band.empty()) colour.Part(*decoded->picture, band, frame.image);
  decoded->converted = all;
}

}  // namespace retarget
