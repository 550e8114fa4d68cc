#include "stages/fit/fit_stage.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>

#include "base/error.h"
#include "base/text.h"

namespace retarget {
namespace {

// Motion cut at its bound in at least this many frames and this share (%) of the fitted ones
// is warned of.
constexpr int64_t kCutFramesToWarn = 5, kCutShareToWarn = 2;

std::string Capitalized(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

const OptionTable<FitOptions>& TableOf(const FitOptions&) {
  static const auto table =
      OptionTable<FitOptions>("fit")
          .Choice("mode", &FitOptions::mode,
                  {{"relative", FitMode::kRelative}, {"absolute", FitMode::kAbsolute}},
                  "expression as the performer's motion from their own rest face (the performer "
                  "is not the subject), or the points themselves (self-reenactment)")
          .Choice("rest", &FitOptions::rest,
                  {{"auto", RestSource::kAuto},
                   {"clip", RestSource::kClip},
                   {"online", RestSource::kOnline}},
                  "relative mode: the performer's rest from the whole clip (a first pass), or "
                  "online as the frames come (one pass); auto: clip for a file, online for a "
                  "live input")
          .Choice("loss", &FitOptions::loss,
                  {{"huber", RobustLoss::kHuber},
                   {"cauchy", RobustLoss::kCauchy},
                   {"none", RobustLoss::kNone}},
                  "robust loss against tracker outliers")
          .Real("loss_px", &FitOptions::loss_px, 0.1, 100.0,
                "distance where the robust loss starts to discount a point")
          .Real("pose_smoothing", &FitOptions::pose_smoothing, 0.0, 100.0,
                "pull of a still head's pose toward the previous frame's (a delay of about this "
                "many frames), eased as the head moves faster than a tracker's jitter")
          .Real("expression_smoothing", &FitOptions::expression_smoothing, 0.0, 100.0,
                "pull of the expression weights toward the previous frame's; delays by about "
                "this many frames")
          .Real("max_extrapolation", &FitOptions::max_extrapolation, 0.0, 1.0,
                "expression weights may go this far beyond [0, 1]")
          .Real("motion_gain", &FitOptions::motion_gain, 0.0, 2.0,
                "share of the performer's motion that no rig photo shows (a wider mouth, a "
                "blink) carried over as motion of the points; 0: the rig's expressions only")
          .Real("jaw_weight", &FitOptions::jaw_weight, 0.0, 1.0,
                "weight of the jaw-line points (they slide along the silhouette) in the "
                "expression fit")
          .Int("max_iterations", &FitOptions::max_iterations, 1, 1000,
               "solver iterations per frame");
  return table;
}
namespace {
// How near its bound a weight counts as pressing on it, a share of the bound.
constexpr double kNearBound = 0.9;
}  // namespace

std::string DescribeNeutral(const PerformerNeutral& neutral, const FaceLayout& layout) {
  if (neutral.empty()) return "the first frame with a face";
  if (neutral.given_frame >= 0)
    return fmt::format("frame {} (--neutral-frame)", neutral.given_frame);
  std::vector<std::string> regions;
  for (size_t r = 0; r < layout.regions.size(); ++r)
    regions.push_back(fmt::format("{} {}", layout.regions[r], neutral.region_frames[r]));
  return fmt::format("{} frames (each region at rest as in frame: {})", neutral.frames,
                     Join(regions, ", "));
}

FitStage::FitStage(const Rig& rig, const RigModel& model, FitOptions options, LostPolicy on_lost,
                   PerformerNeutral neutral, std::unique_ptr<ExpressionTrack> expressions,
                   std::unique_ptr<OnlineRest> online)
    : options_(options),
      on_lost_(on_lost),
      neutral_(std::move(neutral)),
      expressions_(std::move(expressions)),
      online_(std::move(online)),
      fitter_(rig, model, options),
      gaze_(neutral_.gaze) {
  UseRest(neutral_);
}

void FitStage::UseRest(const PerformerNeutral& neutral) {
  fitter_.SetPerformerNeutral(neutral);
  const FaceLayout& layout = fitter_.layout();
  if (layout.has_features() && !neutral.empty())
    for (int e = 0; e < 2; ++e)
      if (const Points eye = PickPoints(neutral.shape, layout.eyes[e]); CountKnown(eye) == 6)
        rest_openness_[e] = EyeOpenness(eye);
}

void FitStage::open(const StreamInfo& stream, StageContext& ctx) {
  if (online_) online_->SetFrameRate(stream.frame_rate.valid() ? stream.frame_rate.value() : 0);
  const std::string how = expressions_                          ? "expression from keyframes"
                          : options_.mode == FitMode::kAbsolute ? "absolute mode (self-reenactment)"
                          : online_ ? "relative mode, the performer's rest found online (from the "
                                      "first second, refined as the frames come)"
                                    : "relative mode, the performer's rest from " +
                                          DescribeNeutral(neutral_, fitter_.layout());
  ctx.log->info("fit: {}; pose delay ~{:.1f} frames, expression delay ~{:.1f} frames", how,
                options_.pose_smoothing, options_.expression_smoothing);
}

void FitStage::process(Frame& frame, StageContext&) {
  const TrackResult& track = frame.Get<TrackResult>();
  if (!track.found) {
    switch (on_lost_) {
      case LostPolicy::kFail:
        throw RunError(fmt::format("no face in frame {} (track.on_lost: fail)", frame.index));
      case LostPolicy::kPassthrough:
        frame.Put(FitResult{});
        frame.status = FrameStatus::kPassthrough;
        return;
      case LostPolicy::kHold:
        frame.Put(last_);
        frame.status = last_.ok ? FrameStatus::kHeld : FrameStatus::kPassthrough;
        held_ += last_.ok;
        return;
    }
  }
  if (online_ && online_->Add(frame.index, track.points)) UseRest(online_->rest());
  iris_reliability_.Add(track.points, track.irises, fitter_.layout(), rest_openness_);
  const Points tracked =
      WithShutEyesClosed(WithLidsClosingTogether(track.points, fitter_.layout(), rest_openness_),
                         track.irises, fitter_.layout(), rest_openness_, iris_reliability_.Of());
  FitResult& r = frame.Put(
      expressions_ ? fitter_.FitWithWeights(tracked, expressions_->At(frame.index), track.trust)
                   : fitter_.Fit(tracked, track.trust));
  // Beyond the photos is where the fit presses on its bound (max_extrapolation): what the
  // performer does and the rig does not show. A little past 0 or 1 is how a mix of
  // another person's expressions fits.
  const double bound = options_.max_extrapolation;
  r.extrapolating = false;
  for (const auto& region : r.region_weights)
    for (double w : region)
      r.extrapolating |= bound > 0 && (w < -kNearBound * bound || w > 1 + kNearBound * bound);
  double confidence = 0;
  const auto reading = FaceGaze(track.irises, track.points, fitter_.layout(), &confidence);
  r.gaze = gaze_.Follow(reading, confidence);
  if (r.gaze && std::isfinite(gaze_.rest().x)) r.gaze_shift = *r.gaze - gaze_.rest();
  if (const auto keyed = expressions_ ? expressions_->GazeAt(frame.index) : std::nullopt) {
    r.gaze_shift = *keyed;  // keyed: the subject's irises go there, not the performer's way
  }
  fell_back_ += r.fell_back;
  not_fitted_ += !r.ok;
  extrapolated_ += r.extrapolating;
  fitted_ += r.ok;
  for (const std::string& cut : r.cut_motion) ++cut_[cut];
  // A frame that could not be fitted shows the last good one: held, as for a lost face.
  frame.status = !r.ok         ? FrameStatus::kPassthrough
                 : r.fell_back ? FrameStatus::kHeld
                               : FrameStatus::kOk;
  if (r.ok && !r.fell_back) last_ = r;
}

StageSummary FitStage::close(StageContext&) {
  StageSummary s;
  s.counts = {{"held", held_},
              {"fits fallen back", fell_back_},
              {"expression extrapolated", extrapolated_},
              {"not fitted", not_fitted_}};
  if (online_) s.counts.push_back({"rest frames seen online", online_->frames_seen()});
  if (not_fitted_)
    s.warnings.push_back(fmt::format(
        "{} frames could not be fitted before a first good one (fewer than four of the rig's "
        "rigid points known, or a shape no face makes) and are shown unchanged",
        not_fitted_));
  // Expression weights beyond the rig's photos are how another person's face is fitted: a
  // figure, not a fault. A warning where the output shows visibly less than the performer
  // does (motion cut at its bound, said by region and direction), but for a moment: a count.
  const int64_t worth = std::max<int64_t>(kCutFramesToWarn, fitted_ * kCutShareToWarn / 100);
  for (const auto& [cut, frames] : cut_) {
    if (frames < worth) {
      s.counts.push_back({cut + " (cut at the bound)", frames});
      continue;
    }
    s.warnings.push_back(fmt::format(
        "{} than the rig's photos and the bound on motion beyond them allow in {:.0f}% of the "
        "frames ({}): the output shows less there; {} would help",
        Capitalized(cut), 100.0 * double(frames) / double(std::max<int64_t>(1, fitted_)), frames,
        PhotoThatHelps(cut)));
  }
  return s;
}

}  // namespace retarget
