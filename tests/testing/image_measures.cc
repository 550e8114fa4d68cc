#include "tests/testing/image_measures.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>

namespace retarget::testing {

double NormalisedPointError(const Points& got, const Points& truth) {
  std::vector<cv::Point2f> t(truth.begin(), truth.end());
  const cv::Rect box = cv::boundingRect(t);
  double sum = 0;
  for (size_t k = 0; k < truth.size(); ++k) sum += cv::norm(got[k] - truth[k]);
  return sum / static_cast<double>(truth.size()) / std::hypot(box.width, box.height);
}

void PointJitter::Add(const Points& got, const Points& truth, double scale) {
  Points error;
  for (size_t k = first_; k < truth.size(); ++k) error.push_back((got[k] - truth[k]) * scale);
  if (previous_.size() == error.size())
    for (size_t k = 0; k < error.size(); ++k) {
      const cv::Point2d d = error[k] - previous_[k];
      sum_ += d.dot(d), ++n_;
    }
  previous_ = std::move(error);
}

double PointJitter::Rms() const { return n_ ? std::sqrt(sum_ / n_) : NAN; }

namespace {

cv::Mat Grey(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  grey.convertTo(grey, CV_32F);
  return grey;
}

double MaskedMean(const cv::Mat& values, const cv::Mat& mask) {
  return mask.empty() ? cv::mean(values)[0] : cv::mean(values, mask)[0];
}

// The kernel r^2 log r^2 (half of r^2 log r, the same spline up to scale).
double Kernel(const cv::Point2d& a, const cv::Point2d& b) {
  const double r2 = (a - b).dot(a - b);
  return r2 > 0 ? r2 * std::log(r2) : 0.0;
}

}  // namespace

Points PaperMarked(const Points& all) {
  Points marked(all.size(), cv::Point2d(NAN, NAN));
  for (int k : {36, 39, 42, 45, 33, 48, 54, 0, 16})
    if (k < static_cast<int>(all.size())) marked[k] = all[k];
  return marked;
}

cv::Mat FaceRegion(const Points& points, cv::Size size, int inset_px) {
  std::vector<cv::Point2f> pts, hull;
  for (const auto& p : points)
    if (IsKnown(p)) pts.emplace_back(p);
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  if (pts.size() < 3) return mask;
  cv::convexHull(pts, hull);
  std::vector<cv::Point> polygon;
  for (const auto& p : hull) polygon.emplace_back(cv::Point(p));
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, 255);
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {inset_px, inset_px}));
  return mask;
}

double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff.convertTo(diff, CV_32F);
  diff = diff.mul(diff);
  const cv::Scalar per_channel = mask.empty() ? cv::mean(diff) : cv::mean(diff, mask);
  double mse = 0;
  for (int c = 0; c < a.channels(); ++c) mse += per_channel[c] / a.channels();
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

double Ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  const cv::Mat x = Grey(a), y = Grey(b);
  const double c1 = 6.5025, c2 = 58.5225;  // (0.01 * 255)^2, (0.03 * 255)^2
  cv::Mat mx, my, sxx, syy, sxy;
  cv::GaussianBlur(x, mx, {11, 11}, 1.5), cv::GaussianBlur(y, my, {11, 11}, 1.5);
  cv::GaussianBlur(x.mul(x), sxx, {11, 11}, 1.5), cv::GaussianBlur(y.mul(y), syy, {11, 11}, 1.5);
  cv::GaussianBlur(x.mul(y), sxy, {11, 11}, 1.5);
  sxx -= mx.mul(mx), syy -= my.mul(my), sxy -= mx.mul(my);
  const cv::Mat num = (2 * mx.mul(my) + c1).mul(2 * sxy + c2);
  const cv::Mat den = (mx.mul(mx) + my.mul(my) + c1).mul(sxx + syy + c2);
  return MaskedMean(num / den, mask);
}

ThinPlateSpline::ThinPlateSpline(const Points& from, const Points& to) {
  Points targets;
  for (size_t k = 0; k < from.size() && k < to.size(); ++k)
    if (IsKnown(from[k]) && IsKnown(to[k])) centres_.push_back(from[k]), targets.push_back(to[k]);
  const int n = static_cast<int>(centres_.size());
  if (n < 3) throw std::runtime_error("a thin-plate spline needs 3 or more points");
  cv::Mat l = cv::Mat::zeros(n + 3, n + 3, CV_64F), rhs = cv::Mat::zeros(n + 3, 2, CV_64F);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) l.at<double>(i, j) = Kernel(centres_[i], centres_[j]);
    const double p[3] = {1, centres_[i].x, centres_[i].y};
    for (int j = 0; j < 3; ++j) l.at<double>(i, n + j) = l.at<double>(n + j, i) = p[j];
    rhs.at<double>(i, 0) = targets[i].x, rhs.at<double>(i, 1) = targets[i].y;
  }
  cv::solve(l, rhs, coefficients_, cv::DECOMP_SVD);
}

cv::Point2d ThinPlateSpline::operator()(const cv::Point2d& p) const {
  const int n = static_cast<int>(centres_.size());
  cv::Point2d out(coefficients_.at<double>(n, 0) + coefficients_.at<double>(n + 1, 0) * p.x +
                      coefficients_.at<double>(n + 2, 0) * p.y,
                  coefficients_.at<double>(n, 1) + coefficients_.at<double>(n + 1, 1) * p.x +
                      coefficients_.at<double>(n + 2, 1) * p.y);
  for (int i = 0; i < n; ++i) {
    const double k = Kernel(p, centres_[i]);
    out += cv::Point2d(k * coefficients_.at<double>(i, 0), k * coefficients_.at<double>(i, 1));
  }
  return out;
}

cv::Mat WarpThinPlate(const cv::Mat& image, const Points& from, const Points& to, cv::Size size) {
  const ThinPlateSpline back(to, from);  // each output pixel's place in `image`
  cv::Mat map_x(size, CV_32F), map_y(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const cv::Point2d s = back({double(x), double(y)});
      map_x.at<float>(y, x) = static_cast<float>(s.x),
                         map_y.at<float>(y, x) = static_cast<float>(s.y);
    }
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(128));
  return out;
}

}  // namespace retarget::testing
