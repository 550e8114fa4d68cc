// Small statistics and ramps shared by the algorithms.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace retarget {

// The median of `v` (the upper one of an even count); NaN when empty.
inline double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// 0 up to `lo`, 1 from `hi`, linear between (lo < hi).
inline double Ramp(double v, double lo, double hi) {
  return std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
}

// 0 up to `from`, 1 from `to`, and the cubic smoothstep between (from < to): a rule eased
// in over a range instead of switched at a threshold.
inline double Smoothstep(double from, double to, double x) {
  const double t = std::clamp((x - from) / (to - from), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace retarget
