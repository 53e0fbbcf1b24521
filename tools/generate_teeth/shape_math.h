#pragma once
/// @file shape_math.h
/// Small smooth building blocks of the analytic tooth shapes: soft maxima, smooth steps, Gaussian bumps
/// and monotone cubic profiles of one variable.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>
#include <vector>

namespace crownlink::toothgen {

/// Smooth maximum (log-sum-exp, softness k in mm). Used as a rounded intersection of the crown's faces.
inline double soft_max(double a, double b, double k) {
  const double m = std::max(a, b);
  return m + k * std::log1p(std::exp(-std::abs(a - b) / k));
}

/// Smooth maximum of n values (log-sum-exp, softness k).
inline double soft_max(const double* values, int n, double k) {
  const double m = *std::max_element(values, values + n);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += std::exp((values[i] - m) / k);
  return m + k * std::log(sum);
}

/// 0 below e0, 1 above e1, C2 quintic (smootherstep) in between.
inline double smooth_step(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

/// exp(-((x - centre) / width)^2).
inline double gauss(double x, double centre, double width) {
  const double u = (x - centre) / width;
  return std::exp(-u * u);
}

/// A C1 monotone cubic (PCHIP, Fritsch–Butland slopes) through knots (t, value), linear beyond the ends.
/// Local extrema of the knot values stay extrema of the curve with zero slope: a height of contour placed
/// at a knot is exactly where the profile peaks.
class Profile {
 public:
  Profile(std::initializer_list<std::pair<double, double>> knots) {
    for (const auto& [t, v] : knots) {
      t_.push_back(t);
      v_.push_back(v);
    }
    const int n = static_cast<int>(t_.size());
    m_.assign(n, 0.0);
    std::vector<double> d(n - 1);
    for (int i = 0; i + 1 < n; ++i) d[i] = (v_[i + 1] - v_[i]) / (t_[i + 1] - t_[i]);
    for (int i = 1; i + 1 < n; ++i) {
      if (d[i - 1] * d[i] <= 0.0) continue;  // extremum or flat: zero slope keeps it monotone
      const double h0 = t_[i] - t_[i - 1], h1 = t_[i + 1] - t_[i];
      m_[i] = 3.0 * (h0 + h1) / ((2.0 * h1 + h0) / d[i - 1] + (h1 + 2.0 * h0) / d[i]);
    }
    m_[0] = d[0];
    m_[n - 1] = d[n - 2];
  }

  double operator()(double t) const {
    const int n = static_cast<int>(t_.size());
    if (t <= t_[0]) return v_[0] + m_[0] * (t - t_[0]);
    if (t >= t_[n - 1]) return v_[n - 1] + m_[n - 1] * (t - t_[n - 1]);
    const int i = static_cast<int>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
    const double h = t_[i + 1] - t_[i];
    const double s = (t - t_[i]) / h;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * v_[i] + (s3 - 2 * s2 + s) * h * m_[i] + (-2 * s3 + 3 * s2) * v_[i + 1] +
           (s3 - s2) * h * m_[i + 1];
  }

 private:
  std::vector<double> t_, v_, m_;
};

}  // namespace crownlink::toothgen
