#include <crownlink/design/linkage.h>

#include <algorithm>
#include <cassert>

namespace crownlink {

LinkageResult linkage_displacement(const Vec3& D, const LocalFrame& frame, const Vec3& scale, LinkageMode mode,
                                   double t_Q, const Vec3& n, const ThicknessRange& range, double safety) {
  LinkageResult r;
  switch (mode) {
    case LinkageMode::None:  // Fig. 8b: q moves exactly as Q
      r.d = D;
      break;
    case LinkageMode::Proportional:
    case LinkageMode::Limited: {
      const Vec3 local = frame.dir_to_local(D);
      r.d = frame.dir_to_world(local.cwiseProduct(scale));  // Eq. 4.6
      break;
    }
  }
  const double dn = (D - r.d).dot(n);  // normal component of Δd
  r.predicted_thickness = t_Q + dn;
  if (mode == LinkageMode::Limited) {
    const double lo = range.lo + std::min(safety, 0.25 * (range.hi - range.lo));
    const double hi = range.hi - std::min(safety, 0.25 * (range.hi - range.lo));
    assert(lo <= hi);
    const double target = std::clamp(r.predicted_thickness, lo, hi);
    if (target != r.predicted_thickness) {
      // Move q along n so that t_Q + (D − d)·n == target.
      r.d += (r.predicted_thickness - target) * n;
      r.predicted_thickness = target;
      r.limited = true;
    }
  }
  return r;
}

}  // namespace crownlink
