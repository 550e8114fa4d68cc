#include "app/debug_video.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "face/face_results.h"
#include "stages/composite/compositor.h"
#include "stages/rig/triangulation.h"

namespace retarget {
namespace {

const cv::Scalar kSourceColours[] = {{60, 60, 230},   {60, 200, 60},  {230, 120, 40},
                                     {40, 200, 220},  {200, 60, 200}, {200, 200, 60},
                                     {120, 120, 255}, {255, 160, 160}};

void Label(cv::Mat& panel, const std::string& text, int line) {
  const cv::Point at(8, 22 + 22 * line);
  cv::putText(panel, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar::all(0), 3, cv::LINE_AA);
  cv::putText(panel, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar::all(255), 1,
              cv::LINE_AA);
}

}  // namespace

Contract DebugVideoStage::contract() const {
  // It empties the original once drawn (it is not needed further).
  return {{ImageSlot(), SlotOf<OriginalImage>(), SlotOf<CompositeResult>()},
          {SlotOf<OriginalImage>()}};
}

void DebugVideoStage::open(const StreamInfo& stream, StageContext& ctx) {
  output_ = std::make_unique<SafeOutput>(path_, overwrite_);
  VideoWriterOptions options;
  options.audio = AudioMode::kNone;
  options.crf = 23;
  auto log = ctx.log;
  writer_ = std::make_unique<VideoWriter>(output_->temp_path(), path_, stream, options,
                                          [log](const std::string& w) { log->warn("{}", w); });
}

cv::Mat DebugVideoStage::Draw(const Frame& frame) const {
  const OriginalImage* kept = frame.Find<OriginalImage>();
  const cv::Mat& original = kept ? kept->image : frame.image;
  const cv::Size full = original.size();
  cv::Mat tracked = original.clone(), synthesized(full, CV_8UC3, cv::Scalar::all(70)),
          sources = synthesized.clone();
  // Tracked points green, those hidden behind a turned head's outline as orange rings.
  if (const TrackResult* track = frame.Find<TrackResult>())
    for (size_t k = 0; k < track->points.size(); ++k) {
      const cv::Point2d& p = track->points[k];
      if (!IsKnown(p)) continue;
      if (track->trust.IsHidden(k))
        cv::circle(tracked, p, 3, {0, 140, 255}, 1, cv::LINE_AA);
      else
        cv::circle(tracked, p, 2, {0, 255, 0}, -1, cv::LINE_AA);
    }
  const SynthesizedFace* face = frame.Find<SynthesizedFace>();
  if (face && !face->roi.empty()) {
    face->bgr.copyTo(synthesized(face->roi), face->mask);
    cv::Vec3d tint(0, 0, 0);
    for (const auto& s : face->sources)
      tint += s.weight * cv::Vec3d(kSourceColours[s.photo % 8].val);
    cv::Mat tinted = synthesized(face->roi).clone();
    cv::Mat colour(tinted.size(), CV_8UC3, cv::Scalar(tint[0], tint[1], tint[2]));
    cv::addWeighted(tinted, 0.45, colour, 0.55, 0, tinted);
    tinted.copyTo(sources(face->roi), face->mask);
  }
  const FitResult* fit = frame.Find<FitResult>();
  if (fit && fit->ok) {
    const Points& p = fit->points;
    for (const auto& t : rig_.triangles) {
      const bool away = SignedArea(p, t) >= 0;
      for (int i = 0; i < 3; ++i)
        cv::line(synthesized, p[t[i]], p[t[(i + 1) % 3]],
                 away ? cv::Scalar(0, 0, 255) : cv::Scalar(80, 220, 80), 1, cv::LINE_AA);
    }
  }
  int line = 1;
  if (face)
    for (const auto& s : face->sources) {
      const std::string text = fmt::format("{} {:.2f}", rig_.photos[s.photo].file, s.weight);
      cv::rectangle(sources, cv::Rect(8, 12 + 22 * line, 14, 14), kSourceColours[s.photo % 8], -1);
      cv::putText(sources, text, {28, 24 + 22 * line}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar::all(255), 1, cv::LINE_AA);
      ++line;
    }
  std::vector<cv::Mat> panels = {tracked, synthesized, sources, frame.image.clone()};
  const char* titles[] = {"reference + tracked points", "synthesized + mesh", "blending sources",
                          "composite"};
  for (int i = 0; i < 4; ++i) Label(panels[i], titles[i], 0);
  const Orientation* o = frame.Find<Orientation>();
  const std::string info = o && o->ok
                               ? fmt::format("frame {}  yaw {:+.1f} pitch {:+.1f} roll {:+.1f}  {}",
                                             frame.index, o->angles.yaw_deg, o->angles.pitch_deg,
                                             o->angles.roll_deg, ToString(frame.status))
                               : fmt::format("frame {}  {}", frame.index, ToString(frame.status));
  Label(panels[3], info, 1);
  // 2 x 2 at half size: the mosaic keeps the frame's size.
  const cv::Size half(full.width / 2, full.height / 2);
  cv::Mat mosaic(full, CV_8UC3, cv::Scalar::all(0));
  for (int i = 0; i < 4; ++i) {
    cv::Mat small;
    cv::resize(panels[i], small, half, 0, 0, cv::INTER_AREA);
    small.copyTo(
        mosaic(cv::Rect((i % 2) * half.width, (i / 2) * half.height, half.width, half.height)));
  }
  return mosaic;
}

void DebugVideoStage::process(Frame& frame, StageContext&) {
  writer_->Write(Draw(frame), frame.pts, frame.duration);
  frame.Put(OriginalImage{});  // the copy is not needed further
}

StageSummary DebugVideoStage::close(StageContext&) {
  writer_->Finish();
  return {};
}

void DebugVideoStage::commit() { output_->Commit(); }

}  // namespace retarget
