#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/smoothing.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace crownlink {

namespace {

void validate(const std::vector<Vec3>& positions, const MeshTopology& topology, const SmoothOptions& o) {
  if (static_cast<int>(positions.size()) != topology.num_vertices())
    throw InputError("smoothing: " + std::to_string(positions.size()) + " positions for a topology of " +
                     std::to_string(topology.num_vertices()) + " vertices");
  if (o.iterations < 0) throw InputError("smoothing: iterations must be >= 0, got " + std::to_string(o.iterations));
  if (o.method == SmoothOptions::Method::Uniform) {
    if (!std::isfinite(o.lambda) || o.lambda <= 0.0 || o.lambda > 1.0)
      throw InputError("smoothing: lambda must be in (0, 1], got " + std::to_string(o.lambda));
  } else {
    if (!std::isfinite(o.taubin_lambda) || o.taubin_lambda <= 0.0 || o.taubin_lambda > 1.0)
      throw InputError("smoothing: taubin_lambda must be in (0, 1], got " + std::to_string(o.taubin_lambda));
    if (!std::isfinite(o.taubin_mu) || o.taubin_mu < -1.0 || o.taubin_mu >= -o.taubin_lambda)
      throw InputError("smoothing: taubin_mu must be in [-1, -taubin_lambda), got " + std::to_string(o.taubin_mu));
  }
}

// The step factors of one pass: {lambda} or {taubin_lambda, taubin_mu}.
int steps(const SmoothOptions& o, double out[2]) {
  if (o.method == SmoothOptions::Method::Uniform) {
    out[0] = o.lambda;
    return 1;
  }
  out[0] = o.taubin_lambda;
  out[1] = o.taubin_mu;
  return 2;
}

// p_v + f (avg(N(v)) − p_v), reading `src` (Eq. 3.3 for f = 1).
inline Vec3 relaxed(const std::vector<Vec3>& src, const MeshTopology& topology, int v, double f) {
  const std::span<const int> nb = topology.neighbors(v);
  if (nb.empty()) return src[static_cast<size_t>(v)];
  Vec3 sum = Vec3::Zero();
  for (int u : nb) sum += src[static_cast<size_t>(u)];
  const Vec3 avg = sum / static_cast<double>(nb.size());
  return f == 1.0 ? avg : Vec3(src[static_cast<size_t>(v)] + f * (avg - src[static_cast<size_t>(v)]));
}

}  // namespace

void smooth(std::vector<Vec3>& positions, const MeshTopology& topology, const SmoothOptions& options,
            std::span<const char> fixed) {
  validate(positions, topology, options);
  if (!fixed.empty() && fixed.size() != positions.size())
    throw InputError("smoothing: fixed has " + std::to_string(fixed.size()) + " entries for " +
                     std::to_string(positions.size()) + " vertices");
  double f[2];
  const int ns = steps(options, f);
  const int nv = static_cast<int>(positions.size());
  std::vector<Vec3> next(positions);  // fixed and isolated vertices keep their values in both buffers
  for (int it = 0; it < options.iterations; ++it)
    for (int s = 0; s < ns; ++s) {
      for (int v = 0; v < nv; ++v)
        if (fixed.empty() || !fixed[static_cast<size_t>(v)])
          next[static_cast<size_t>(v)] = relaxed(positions, topology, v, f[s]);
      positions.swap(next);
    }
}

void smooth(std::vector<Vec3>& positions, const MeshTopology& topology, const SmoothOptions& options,
            std::span<const int> active) {
  validate(positions, topology, options);
  const int nv = static_cast<int>(positions.size());
  std::vector<int> act(active.begin(), active.end());
  for (int v : act)
    if (v < 0 || v >= nv)
      throw InputError("smoothing: active vertex " + std::to_string(v) + " is not in [0, " + std::to_string(nv) + ")");
  std::sort(act.begin(), act.end());
  act.erase(std::unique(act.begin(), act.end()), act.end());
  double f[2];
  const int ns = steps(options, f);
  std::vector<Vec3> moved(act.size());
  for (int it = 0; it < options.iterations; ++it)
    for (int s = 0; s < ns; ++s) {
      for (size_t a = 0; a < act.size(); ++a) moved[a] = relaxed(positions, topology, act[a], f[s]);
      for (size_t a = 0; a < act.size(); ++a) positions[static_cast<size_t>(act[a])] = moved[a];
    }
}

void smooth_along_closed_polyline(std::span<const Vec3> points, std::vector<Vec3>& values, double sigma) {
  if (!(sigma >= 0.0) || !std::isfinite(sigma))
    throw InputError("polyline smoothing: sigma must be a non-negative number of mm, not " + std::to_string(sigma));
  if (values.size() != points.size())
    throw InputError("polyline smoothing: " + std::to_string(values.size()) + " values for " +
                     std::to_string(points.size()) + " points");
  const size_t n = points.size();
  if (n < 3 || sigma == 0.0) return;
  std::vector<double> segment(n);  // segment[i] = |points[i + 1] - points[i]|
  double length = 0.0;
  for (size_t i = 0; i < n; ++i) length += segment[i] = (points[(i + 1) % n] - points[i]).norm();
  const double h = length / static_cast<double>(n);
  if (!(h > 0.0)) return;
  // A half step of the umbrella adds about h^2 / 2 of variance (mm^2 of arc length).
  const int passes = static_cast<int>(std::ceil(2.0 * sigma * sigma / (h * h)));
  std::vector<Vec3> next(values);
  for (int pass = 0; pass < passes; ++pass) {
    for (size_t i = 0; i < n; ++i) {
      const size_t before = (i + n - 1) % n, after = (i + 1) % n;
      const double lb = segment[before], la = segment[i];
      // Inverse-length weights 1/lb, 1/la (scaled by lb la); a repeated point takes the plain average.
      const double wb = lb > 0.0 && la > 0.0 ? la : 1.0, wa = lb > 0.0 && la > 0.0 ? lb : 1.0;
      next[i] = 0.5 * values[i] + 0.5 * (wb * values[before] + wa * values[after]) / (wb + wa);
    }
    values.swap(next);
  }
}

}  // namespace crownlink
