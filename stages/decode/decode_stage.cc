#include "stages/decode/decode_stage.h"

namespace retarget {

const OptionTable<DecodeOptions>& TableOf(const DecodeOptions&) {
  static const auto table =
      OptionTable<DecodeOptions>("decode")
          .Int("threads", &DecodeOptions::threads, 0, 64,
               "decoder threads, 0 = one per four cores (the encoder and the stages fill the rest)")
          .Real("max_megapixels", &DecodeOptions::max_megapixels, 0.01, 1000.0,
                "frames larger than this are refused")
          .Bool("strict", &DecodeOptions::strict,
                "stop at the first decode error instead of concealing it")
          .Real("max_error_rate", &DecodeOptions::max_error_rate, 0.0, 1.0,
                "share of damaged frames above which the run fails");
  return table;
}

int64_t DecodeSource::restrict(const FrameRange& range) {
  range_ = range;
  return range.start.frame;
}

StreamInfo DecodeSource::open(StageContext& ctx) {
  VideoReaderOptions reader_options = options_;
  reader_options.keep_source = true;  // for the encoder (DecodedPicture)
  if (!range_.whole())                // frames before the range's warm-up are only counted
    reader_options.picture_wanted = [this](int64_t frame, int64_t pts) {
      return range_.PlaceOf(frame, pts, reader_->info()) != FrameRange::Place::kBefore;
    };
  reader_ = std::make_unique<VideoReader>(path_, reader_options);
  const bool seek = range_.start.frame > 0;
  if (seek && reader_->StartAt(range_.start.frame, range_.start.pts)) {
    ctx.log->debug("{}: starting at key frame {}", path_, range_.start.frame);
  } else if (seek) {
    // The key frame is not where the first pass saw it: decode from the start instead, and
    // hand out frames from the same one on.
    ctx.log->info("{}: seeking to frame {} landed elsewhere; decoding from the start", path_,
                  range_.start.frame);
    reader_ = std::make_unique<VideoReader>(path_, reader_options);
    skip_until_ = range_.start.frame;
  }
  const StreamInfo& s = reader_->info();
  ctx.log->info("{}: {} {}x{}, {}/{} fps, {} frames{}", s.path, s.codec, s.width, s.height,
                s.frame_rate.num, s.frame_rate.den, s.frames_expected,
                s.rotation_deg ? fmt::format(", rotated {} degrees", s.rotation_deg) : "");
  if (!reader_->stats().rotation_note.empty())
    ctx.log->warn("{}: {}", path_, reader_->stats().rotation_note);
  return s;
}

std::optional<std::chrono::steady_clock::time_point> DecodeSource::due(const Frame& frame) {
  if (!options_.paced) return {};
  if (paced_from_pts_ == INT64_MIN) {
    paced_from_pts_ = frame.pts;
    paced_from_ = std::chrono::steady_clock::now();
  }
  const double due_s = double(frame.pts - paced_from_pts_) * reader_->info().time_base.value();
  return paced_from_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(due_s));
}

bool DecodeSource::next(Frame& frame, StageContext&) {
  DecodedFrame decoded;
  do {
    if (!reader_->Read(&decoded)) return false;
  } while (read_++ < skip_until_);
  frame.image = std::move(decoded.bgr);
  frame.Put(DecodedPicture{std::move(decoded.source), {}, decoded.colour_pending, {}});
  frame.pts = decoded.pts;
  frame.duration = decoded.duration;
  frame.corrupt = decoded.corrupt;
  frame.key = decoded.key;
  return true;
}

StageSummary DecodeSource::close(StageContext&) {
  const DecodeStats& st = reader_->stats();
  StageSummary summary;
  summary.counts = {{"frames", st.frames},
                    {"corrupt", st.corrupt},
                    {"repeated", st.repeated},
                    {"decode errors", st.decode_errors},
                    {"timestamps fixed", st.pts_fixed},
                    {"resized", st.resized}};
  if (st.corrupt)
    summary.warnings.push_back(
        fmt::format("{} damaged frames were concealed ({} repeated)", st.corrupt, st.repeated));
  if (st.ended_early) summary.warnings.push_back("input ended early: " + st.end_note);
  if (st.stalled)
    summary.warnings.push_back(fmt::format(
        "the input stalled: nothing arrived for {:g} s (--input-timeout); the job ended there, "
        "its outputs finished",
        options_.stall_timeout_s));
  if (st.stopped) summary.counts.push_back({"stopped by a signal", 1});
  if (st.pts_fixed)
    summary.warnings.push_back(
        fmt::format("{} missing or repeated timestamps were synthesized", st.pts_fixed));
  if (st.resized)
    summary.warnings.push_back(
        fmt::format("{} frames changed size mid-stream and were fitted to {}x{}", st.resized,
                    reader_->info().width, reader_->info().height));
  reader_->CheckErrorRate();
  return summary;
}

}  // namespace retarget
