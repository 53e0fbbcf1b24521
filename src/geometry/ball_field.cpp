// The distance field of a union of balls. See ball_field.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/ball_field.h>

#include <algorithm>
#include <cmath>

namespace crownlink {

BallField::BallField(std::vector<Vec3> centres, std::vector<double> radii) : radii_(std::move(radii)) {
  if (centres.size() != radii_.size())
    throw InputError("ball field: " + std::to_string(centres.size()) + " centres but " +
                     std::to_string(radii_.size()) + " radii");
  for (double r : radii_)
    if (!std::isfinite(r) || r < 0) throw InputError("ball field: a radius is negative or not finite");
  index_ = PointIndex(std::move(centres));
  update_max();
}

void BallField::update_max() {
  r_max_ = 0.0;
  for (double r : radii_) r_max_ = std::max(r_max_, r);
}

BallField::Nearest BallField::nearest(const Vec3& x, double slack) const {
  thread_local std::vector<Neighbor> near;
  index_.radius_neighbors(x, r_max_ + slack, near, false);
  Nearest best;
  best.phi = slack;
  for (const Neighbor& n : near) {
    const double f = n.distance - radii_[n.index];
    if (f < best.phi) {
      best.phi = f;
      best.centre = index_.points()[n.index];
      best.found = true;
    }
  }
  if (!best.found) best.phi = std::clamp(best.phi, 0.0, std::max(slack, 0.0));
  return best;
}

bool BallField::project(Vec3& x, double slack, double tol) const {
  for (int step = 0; step < 32; ++step) {
    const Nearest n = nearest(x, slack);
    if (!n.found) return false;
    const Vec3 away = x - n.centre;
    const double len = away.norm();
    if (len < 1e-12) return false;
    if (n.phi >= 0) {
      x -= n.phi * away / len;
      return true;
    }
    if (n.phi > -tol) return true;
    x += (-n.phi + 0.25 * tol) * away / len;
  }
  return false;
}

}  // namespace crownlink
