// A cascade of regression trees (Kazemi and Sullivan, "One millisecond face alignment"), read
// from a file in dlib's shape_predictor format and evaluated as dlib evaluates it, with the
// points left at sub-pixel precision instead of rounded to whole pixels.
//
// Why not dlib::shape_predictor itself: dlib reads its 100 MB model a byte at a time through
// an istream into 120,000 separately allocated leaf vectors, which takes most of a second
// (and twice the model in memory while it is read); this reads it in large blocks into one
// block of memory, in a fraction of that.
//
// Faster still, a build step writes the model compiled (ShapeModel::WriteCompiled): its
// arrays as they lie in memory, the leaves page-aligned. Mapped from the page cache, that
// needs neither parsing nor 65 MB of fresh memory (which on virtual machines costs more to
// fault in than the parse): the model is ready in milliseconds instead of ~0.3 s.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stages/rig/pts_io.h"

namespace retarget {

class ShapeModel {
 public:
  // std::runtime_error saying what is wrong when the file cannot be read or is not a
  // well-formed shape_predictor (truncated, old text format, indices out of range, ...).
  static ShapeModel Read(const std::string& path);

  // The model of `path` from its compiled copy `compiled` when that was made from this very
  // file (the same size and modification time) and is whole; else read from `path`.
  static ShapeModel Load(const std::string& path, const std::string& compiled);
  // The compiled copy, or nothing when it is missing, stale (made from another file than
  // `source` as it is now) or damaged.
  static std::optional<ShapeModel> MapCompiled(const std::string& compiled,
                                               const std::string& source);
  // Writes the compiled copy of this model, read from `source` (whose size and time it
  // records); std::runtime_error when it cannot be written.
  void WriteCompiled(const std::string& compiled, const std::string& source) const;

  int NumParts() const { return static_cast<int>(initial_shape_.size() / 2); }
  int NumCascades() const { return static_cast<int>(cascades_.size()); }

  // The points of the face in `box` of an 8-bit grey image, pixel centres at integers:
  // dlib's rectangle(box.x, box.y, box.x + width - 1, box.y + height - 1).
  Points Predict(const cv::Mat& gray, const cv::Rect& box) const;
  // The same started from `start` (image px, every point known) instead of the mean shape:
  // a face turned far, whose posed mean face the cascade refines better than the frontal
  // mean shape it was trained from.
  Points Predict(const cv::Mat& gray, const cv::Rect& box, const Points& start) const;

 private:
  struct Split {
    uint32_t idx1, idx2;  // feature pixels compared
    float thresh;
  };
  struct Tree {
    size_t first_split;  // splits_[first_split .. first_split + n_splits)
    size_t n_splits;
    size_t first_leaf;  // leaves_ offset of the first of n_splits + 1 leaf vectors
  };
  struct Cascade {
    size_t first_tree, n_trees;
    size_t first_pixel, n_pixels;  // its feature pixels in anchors_, dx_ and dy_
  };

  Points PredictFrom(const cv::Mat& gray, const cv::Rect& box, std::vector<float> shape) const;

  // Checks that every index is in range (so Predict needs no checks) and computes centred_
  // and spread_; std::runtime_error otherwise.
  void Prepare();

  std::vector<float> initial_shape_;  // x0, y0, x1, y1, ... in the unit box
  std::vector<double> centred_;       // the same about its mean, for the similarity fits
  double spread_ = 0;                 // sum of centred_'s squares
  std::vector<Cascade> cascades_;
  std::vector<uint32_t> anchors_;  // feature pixel i: the shape point it is placed from
  std::vector<float> dx_, dy_;     // and its offset from that point in the mean shape
  std::vector<Tree> trees_;
  std::vector<Split> splits_;
  // Every leaf's shape increment, initial_shape_.size() each: n_leaf_values_ floats, in a
  // vector or in the compiled file's mapping (shared by copies of the model).
  std::shared_ptr<const float> leaves_;
  size_t n_leaf_values_ = 0;
};

}  // namespace retarget
