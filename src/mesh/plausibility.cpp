#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/plausibility.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace crownlink {
namespace {

std::string num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

/// "1 hole", "3 holes".
std::string count(std::size_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

/// A unit a tooth may have been written in: the factor to millimetres.
struct Unit {
  const char* name;
  double to_mm;
  const char* factor;
};

}  // namespace

std::string tooth_plausibility_problem(const MeshFacts& f, const std::string& name, const PlausibilityOptions& o) {
  const double d = f.bbox_diagonal;
  const std::string range = num(o.min_diagonal_mm) + " to " + num(o.max_diagonal_mm);
  if (f.num_faces == 0 || !std::isfinite(d) || !(d > 0)) {
    return name + ": the model has no extent (all its points coincide): it is not a tooth";
  }
  if (d < o.min_diagonal_mm || d > o.max_diagonal_mm) {
    // The unit that brings the size closest to a typical tooth, if any brings it into range.
    static const Unit units[] = {{"metres", 1000.0, "1000"},
                                 {"inches", 25.4, "25.4"},
                                 {"centimetres", 10.0, "10"},
                                 {"micrometres", 0.001, "0.001"}};
    const Unit* best = nullptr;
    double best_distance = 0;
    for (const Unit& u : units) {
      const double mm = d * u.to_mm;
      if (mm < o.min_diagonal_mm || mm > o.max_diagonal_mm) continue;
      const double distance = std::abs(std::log(mm / o.typical_diagonal_mm));
      if (best == nullptr || distance < best_distance) {
        best = &u;
        best_distance = distance;
      }
    }
    const std::string found = name + ": the model is " + num(d) + " units across (bounding box " +
                              num(f.bbox_size.x()) + " x " + num(f.bbox_size.y()) + " x " + num(f.bbox_size.z()) +
                              "), but one tooth in millimetres is " + range + " mm across";
    if (d > o.max_diagonal_mm && d <= 4.0 * o.max_diagonal_mm) {
      return found + ": it looks like a full arch or several teeth (" +
             count(f.boundary_loops.size(), "boundary loop") + ", " +
             count(static_cast<std::size_t>(f.components), "component") +
             "); cut out the one crown to design and load it alone";
    }
    if (best != nullptr) {
      return found + ": it looks like " + best->name + "; scale it by " + best->factor + " (to " +
             num(d * best->to_mm) + " mm) and load it again";
    }
    return found + ": check the units of the export (CrownLink expects one tooth in millimetres)";
  }
  if (o.require_margin && f.boundary_loops.empty()) {
    return name +
           ": the mesh is closed (no boundary loop), so it has no margin: CrownLink designs an open crown "
           "whose one boundary loop is the margin; cut the tooth at the margin line (remove its base) and "
           "load the open crown";
  }
  if (o.require_one_loop && f.boundary_loops.size() > 1) {
    std::string holes;
    const std::size_t listed = f.boundary_loops.size() - 1 < 5 ? f.boundary_loops.size() - 1 : 5;
    for (std::size_t i = 1; i <= listed; ++i) {
      if (i > 1) holes += ", ";
      holes += num(f.boundary_loops[i].length) + " mm";
    }
    if (f.boundary_loops.size() - 1 > listed) holes += ", ...";
    return name + ": the surface has " + std::to_string(f.boundary_loops.size()) +
           " boundary loops: the margin (the longest, " + num(f.boundary_loops[0].length) + " mm) and " +
           count(f.boundary_loops.size() - 1, "hole") + " (" + holes +
           " around); CrownLink needs one boundary loop, the margin: fill the holes in the scan software and "
           "load it again";
  }
  return {};
}

std::string tooth_plausibility_problem(const TriMesh& mesh, const std::string& name, const PlausibilityOptions& o) {
  return tooth_plausibility_problem(compute_facts(mesh), name, o);
}

void require_plausible_tooth(const TriMesh& mesh, const std::string& name, const PlausibilityOptions& o) {
  const std::string problem = tooth_plausibility_problem(mesh, name, o);
  if (!problem.empty()) throw InputError(problem);
}

}  // namespace crownlink
