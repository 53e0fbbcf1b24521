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
        if (fixed.empty() || !fixed[static_cast<size_t>(v)]) next[static_cast<size_t>(v)] = relaxed(positions, topology, v, f[s]);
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

}  // namespace crownlink
