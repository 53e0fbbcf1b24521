// Undercuts along a path of insertion. See undercut.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/geometry/undercut.h>
#include <crownlink/geometry/vertex_normals.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace crownlink {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kVerticalSlack = 1e-9;  // in the cosine: exactly vertical walls are not undercut
constexpr double kOnEdge = 1e-9;         // mm: a ray this close to a face's edge counts as inside it

void check_mesh_and_axis(const TriMesh& mesh, const Vec3& axis, double tolerance_deg) {
  if (!axis.allFinite() || axis.norm() == 0.0)
    throw InputError("undercuts: the path of insertion must be a finite, non-zero direction");
  if (!(tolerance_deg >= 0.0 && tolerance_deg < 90.0))
    throw InputError("undercuts: tolerance_deg must be in [0, 90), got " + std::to_string(tolerance_deg));
  const int nv = mesh.num_vertices();
  for (int v = 0; v < nv; ++v)
    if (!mesh.vertices[v].allFinite())
      throw InputError("undercuts: vertex " + std::to_string(v) + " has a non-finite coordinate");
  for (const Triangle& f : mesh.faces)
    for (const int v : f)
      if (v < 0 || v >= nv)
        throw InputError("undercuts: face index " + std::to_string(v) + " outside the " + std::to_string(nv) +
                         " vertices");
}

/// Two unit vectors completing `a` (unit) to an orthonormal frame: the plane across the axis.
std::array<Vec3, 2> across(const Vec3& a) {
  const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = a.cross(helper).normalized();
  return {e1, a.cross(e1)};
}

/// The faces projected along the axis, bucketed in a uniform 2-D grid by their projected boxes.
struct ProjectedFaces {
  std::vector<std::array<double, 2>> xy;  // #V projected positions
  std::vector<double> height;             // #V positions along the axis
  std::vector<double> face_top;           // #F highest corner
  double min_x = 0, min_y = 0, cell = 1;
  int nx = 1, ny = 1;
  std::vector<int> cell_start, cell_faces;  // CSR: the faces whose box meets each cell

  [[nodiscard]] int cell_x(double x) const { return std::clamp(static_cast<int>((x - min_x) / cell), 0, nx - 1); }
  [[nodiscard]] int cell_y(double y) const { return std::clamp(static_cast<int>((y - min_y) / cell), 0, ny - 1); }
};

ProjectedFaces project_faces(const TriMesh& mesh, const Vec3& a) {
  const auto [e1, e2] = across(a);
  ProjectedFaces p;
  const int nv = mesh.num_vertices();
  const int nf = mesh.num_faces();
  p.xy.resize(nv);
  p.height.resize(nv);
  double max_x = -1e300, max_y = -1e300;
  p.min_x = p.min_y = 1e300;
  for (int i = 0; i < nv; ++i) {
    const Vec3& v = mesh.vertices[i];
    p.xy[i] = {v.dot(e1), v.dot(e2)};
    p.height[i] = v.dot(a);
    p.min_x = std::min(p.min_x, p.xy[i][0]);
    p.min_y = std::min(p.min_y, p.xy[i][1]);
    max_x = std::max(max_x, p.xy[i][0]);
    max_y = std::max(max_y, p.xy[i][1]);
  }
  p.face_top.resize(nf);
  double extent_sum = 0;
  for (int f = 0; f < nf; ++f) {
    const Triangle& t = mesh.faces[f];
    p.face_top[f] = std::max({p.height[t[0]], p.height[t[1]], p.height[t[2]]});
    for (int k = 0; k < 3; ++k) {
      const auto& u = p.xy[t[k]];
      const auto& w = p.xy[t[(k + 1) % 3]];
      extent_sum += std::max(std::abs(u[0] - w[0]), std::abs(u[1] - w[1]));
    }
  }
  const double width = std::max(max_x - p.min_x, max_y - p.min_y);
  // Cells of about two mean projected edges, at most 512 a side.
  const double mean_edge = nf > 0 ? extent_sum / (3.0 * nf) : 1.0;
  p.cell = std::max({2.0 * mean_edge, width / 512.0, 1e-9});
  p.nx = static_cast<int>((max_x - p.min_x) / p.cell) + 1;
  p.ny = static_cast<int>((max_y - p.min_y) / p.cell) + 1;
  std::vector<int> count(static_cast<size_t>(p.nx) * p.ny + 1, 0);
  auto for_cells = [&](int f, auto&& visit) {
    const Triangle& t = mesh.faces[f];
    const auto& a0 = p.xy[t[0]];
    const auto& a1 = p.xy[t[1]];
    const auto& a2 = p.xy[t[2]];
    const int x0 = p.cell_x(std::min({a0[0], a1[0], a2[0]})), x1 = p.cell_x(std::max({a0[0], a1[0], a2[0]}));
    const int y0 = p.cell_y(std::min({a0[1], a1[1], a2[1]})), y1 = p.cell_y(std::max({a0[1], a1[1], a2[1]}));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) visit(y * p.nx + x);
  };
  for (int f = 0; f < nf; ++f) for_cells(f, [&](int c) { ++count[c + 1]; });
  for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  p.cell_start = count;
  p.cell_faces.resize(static_cast<size_t>(count.back()));
  for (int f = 0; f < nf; ++f) for_cells(f, [&](int c) { p.cell_faces[count[c]++] = f; });
  return p;
}

/// The part of the ray P + t·U (t ≥ 0) inside face f clipped to height ≥ h, seen along the axis, as
/// [t0, t1]; false when the ray misses it or the clipped face has no area seen along the axis.
bool ray_interval(const ProjectedFaces& p, const Triangle& face, double h, const std::array<double, 2>& P,
                  const std::array<double, 2>& U, double& t0, double& t1) {
  // Clip the triangle to the half-space height ≥ h (Sutherland–Hodgman, one plane): at most 4 corners.
  std::array<std::array<double, 2>, 4> poly{};
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const int i = face[k], j = face[(k + 1) % 3];
    const double hi = p.height[i] - h, hj = p.height[j] - h;
    if (hi >= 0) poly[n++] = p.xy[i];
    if ((hi >= 0) != (hj >= 0)) {
      const double s = hi / (hi - hj);
      poly[n++] = {p.xy[i][0] + s * (p.xy[j][0] - p.xy[i][0]), p.xy[i][1] + s * (p.xy[j][1] - p.xy[i][1])};
    }
  }
  if (n < 3) return false;
  double area2 = 0;
  for (int k = 0; k < n; ++k) {
    const auto& u = poly[k];
    const auto& w = poly[(k + 1) % n];
    area2 += u[0] * w[1] - u[1] * w[0];
  }
  if (std::abs(area2) < 1e-18) return false;  // a vertical face: it covers nothing seen along the axis
  const double side = area2 > 0 ? 1.0 : -1.0;
  // Cyrus–Beck: the clipped face is convex; intersect the ray with each edge's inner half-plane.
  t0 = 0.0;
  t1 = 1e300;
  for (int k = 0; k < n; ++k) {
    const auto& u = poly[k];
    const auto& w = poly[(k + 1) % n];
    const double ex = w[0] - u[0], ey = w[1] - u[1];
    const double length = std::sqrt(ex * ex + ey * ey);  // not std::hypot: it took 40 % of the time here
    if (length == 0.0) continue;
    // Signed distance of P inside the edge's line, mm, and its rate along the ray. A ray along a shared
    // edge (rays often run along the projected edges of a ring) stays in both faces: kOnEdge.
    const double base = side * (ex * (P[1] - u[1]) - ey * (P[0] - u[0])) / length + kOnEdge;
    const double slope = side * (ex * U[1] - ey * U[0]) / length;
    if (std::abs(slope) < 1e-12) {
      if (base < 0.0) return false;
    } else if (slope > 0.0) {
      t0 = std::max(t0, -base / slope);
    } else {
      t1 = std::min(t1, -base / slope);
    }
    if (t0 > t1) return false;
  }
  return true;
}

/// Where the ray P + t·U at height h first meets face f (a face spanning the height h, cut by the plane
/// there in a segment), as t > 0; +inf when it does not.
double ray_hit(const ProjectedFaces& p, const Triangle& face, double h, const std::array<double, 2>& P,
               const std::array<double, 2>& U) {
  std::array<std::array<double, 2>, 2> end{};
  int n = 0;
  for (int k = 0; k < 3 && n < 2; ++k) {
    const int i = face[k], j = face[(k + 1) % 3];
    const double hi = p.height[i] - h, hj = p.height[j] - h;
    if ((hi >= 0) == (hj >= 0)) continue;
    const double s = hi / (hi - hj);
    end[n++] = {p.xy[i][0] + s * (p.xy[j][0] - p.xy[i][0]), p.xy[i][1] + s * (p.xy[j][1] - p.xy[i][1])};
  }
  if (n < 2) return std::numeric_limits<double>::infinity();
  // Solve P + t·U = end0 + s·(end1 − end0) for t > 0, s in [0, 1].
  const double dx = end[1][0] - end[0][0], dy = end[1][1] - end[0][1];
  const double denom = U[0] * dy - U[1] * dx;
  if (std::abs(denom) < 1e-15) return std::numeric_limits<double>::infinity();  // parallel: grazes at most
  const double wx = end[0][0] - P[0], wy = end[0][1] - P[1];
  const double t = (wx * dy - wy * dx) / denom;
  const double s = (wx * U[1] - wy * U[0]) / denom;
  if (t <= kOnEdge || s < 0.0 || s > 1.0) return std::numeric_limits<double>::infinity();
  return t;
}

struct RayScratch {
  std::vector<unsigned> seen;  // #F stamp of the last ray that tested the face
  unsigned stamp = 0;
  std::vector<std::array<double, 2>> pending;
};

/// The depth of vertex v: the end of the run of covered ray from t = 0, or the first face the ray meets at
/// its height if that comes sooner (the ray entered the solid again: a hollow under an overhang ends
/// there, see Undercuts::depth).
double undercut_depth(const TriMesh& mesh, const ProjectedFaces& p, int v, const std::array<double, 2>& U,
                      RayScratch& scratch) {
  const std::array<double, 2> P = p.xy[v];
  const double h = p.height[v];
  if (++scratch.stamp == 0) {
    std::fill(scratch.seen.begin(), scratch.seen.end(), 0U);
    scratch.stamp = 1;
  }
  scratch.pending.clear();
  constexpr double kJoin = 1e-7;                          // mm: intervals of faces sharing an edge meet within rounding
  double reach = 0.0;                                     // the covered run from t = 0
  double wall = std::numeric_limits<double>::infinity();  // the first face the ray meets at its height
  // 2-D DDA through the grid cells along the ray.
  int cx = p.cell_x(P[0]), cy = p.cell_y(P[1]);
  const int step_x = U[0] > 0 ? 1 : -1, step_y = U[1] > 0 ? 1 : -1;
  auto next_boundary = [&](double origin, double min, int c, int step, double dir) {
    if (dir == 0.0) return 1e300;
    const double edge = min + (c + (step > 0 ? 1 : 0)) * p.cell;
    return std::max(0.0, (edge - origin) / dir);
  };
  double tx = next_boundary(P[0], p.min_x, cx, step_x, U[0]);
  double ty = next_boundary(P[1], p.min_y, cy, step_y, U[1]);
  const double dtx = U[0] != 0.0 ? p.cell / std::abs(U[0]) : 1e300;
  const double dty = U[1] != 0.0 ? p.cell / std::abs(U[1]) : 1e300;
  double cell_entry = 0.0;
  while (true) {
    // Every interval found later starts in a later cell (a gap), and every wall found later lies beyond.
    if (cell_entry > std::min(reach + kJoin, wall)) break;
    const int c = cy * p.nx + cx;
    for (int k = p.cell_start[c]; k < p.cell_start[c + 1]; ++k) {
      const int f = p.cell_faces[k];
      if (scratch.seen[f] == scratch.stamp) continue;
      scratch.seen[f] = scratch.stamp;
      if (p.face_top[f] <= h) continue;
      const Triangle& face = mesh.faces[f];
      double t0 = 0, t1 = 0;
      if (ray_interval(p, face, h, P, U, t0, t1)) scratch.pending.push_back({t0, t1});
      if (face[0] != v && face[1] != v && face[2] != v) wall = std::min(wall, ray_hit(p, face, h, P, U));
    }
    // Extend the run from t = 0 by every interval that now joins it.
    bool grew = true;
    while (grew) {
      grew = false;
      for (auto& iv : scratch.pending) {
        if (iv[0] <= reach + kJoin && iv[1] > reach) {
          reach = iv[1];
          grew = true;
        }
      }
    }
    if (tx < ty) {
      cell_entry = tx;
      tx += dtx;
      cx += step_x;
      if (cx < 0 || cx >= p.nx) break;
    } else {
      cell_entry = ty;
      ty += dty;
      cy += step_y;
      if (cy < 0 || cy >= p.ny) break;
    }
  }
  return std::min(reach, wall);
}

/// Σ area of the faces with unit normal n·a < threshold.
double area_facing_below(const std::vector<Vec3>& face_normal, const std::vector<double>& face_area, const Vec3& a,
                         double threshold) {
  double sum = 0;
  for (size_t f = 0; f < face_normal.size(); ++f)
    if (face_normal[f].dot(a) < threshold) sum += face_area[f];
  return sum;
}

void face_normals_and_areas(const TriMesh& mesh, std::vector<Vec3>& normal, std::vector<double>& area) {
  normal.assign(mesh.faces.size(), Vec3::Zero());
  area.assign(mesh.faces.size(), 0.0);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const Vec3 c = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double n = c.norm();
    if (n > 0) {
      normal[f] = c / n;
      area[f] = 0.5 * n;
    }
  }
}

}  // namespace

Undercuts find_undercuts(const TriMesh& mesh, const Vec3& axis, const UndercutOptions& options) {
  check_mesh_and_axis(mesh, axis, options.tolerance_deg);
  Undercuts u;
  u.axis = axis.normalized();
  const Vec3& a = u.axis;
  const double threshold = -std::sin(options.tolerance_deg * kPi / 180.0) - kVerticalSlack;

  std::vector<Vec3> face_normal;
  std::vector<double> face_area;
  face_normals_and_areas(mesh, face_normal, face_area);
  u.face_undercut.assign(mesh.faces.size(), 0);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    u.area += face_area[f];
    if (face_area[f] > 0 && face_normal[f].dot(a) < threshold) {
      u.face_undercut[f] = 1;
      u.undercut_area += face_area[f];
    }
  }

  const int nv = mesh.num_vertices();
  u.depth.assign(nv, 0.0);
  if (mesh.faces.empty()) return u;
  const std::vector<Vec3> normal = vertex_normals(mesh, NormalWeighting::Angle);
  const ProjectedFaces projected = project_faces(mesh, a);
  const std::array<Vec3, 2> plane = across(a);  // named, not bound: the lambda below reads them
  const Vec3& e1 = plane[0];
  const Vec3& e2 = plane[1];
  std::vector<int> undercut_vertices;
  for (int v = 0; v < nv; ++v)
    if (normal[v].dot(a) < threshold) undercut_vertices.push_back(v);
  // Depths are measured on walls facing away from the mesh's axis (the projected centre), as an
  // abutment's do. A vertex facing toward it (inside a hollow, or an ear of a ragged margin turned in)
  // would measure across the whole hollow under the surface: it gets no depth. A vertex whose normal
  // has no direction across the axis faces straight down; it is measured away from the centre.
  std::array<double, 2> centre{0, 0};
  for (const auto& q : projected.xy) centre = {centre[0] + q[0] / nv, centre[1] + q[1] / nv};
  ChunkOptions chunks;
  chunks.chunk = 128;
  chunks.min_per_thread = 256;
  parallel_chunks(
      static_cast<int>(undercut_vertices.size()),
      [&](int begin, int end) {
        RayScratch scratch;
        scratch.seen.assign(mesh.faces.size(), 0U);
        for (int i = begin; i < end; ++i) {
          const int v = undercut_vertices[i];
          std::array<double, 2> U{normal[v].dot(e1), normal[v].dot(e2)};
          const std::array<double, 2> outward{projected.xy[v][0] - centre[0], projected.xy[v][1] - centre[1]};
          if (std::hypot(U[0], U[1]) < 1e-6) U = outward;
          if (U[0] * outward[0] + U[1] * outward[1] < 0.0) continue;
          const double len = std::hypot(U[0], U[1]);
          U = len > 1e-12 ? std::array<double, 2>{U[0] / len, U[1] / len} : std::array<double, 2>{1.0, 0.0};
          u.depth[v] = undercut_depth(mesh, projected, v, U, scratch);
        }
      },
      chunks);
  for (int v = 0; v < nv; ++v) {
    if (u.depth[v] > u.max_depth) {
      u.max_depth = u.depth[v];
      u.deepest_vertex = v;
    }
  }
  return u;
}

InsertionAxis least_undercut_axis(const TriMesh& mesh, const Vec3& reference, const InsertionSearchOptions& options) {
  check_mesh_and_axis(mesh, reference, options.tolerance_deg);
  if (!(options.max_tilt_deg >= 0.0 && options.max_tilt_deg < 90.0))
    throw InputError("least_undercut_axis: max_tilt_deg must be in [0, 90), got " +
                     std::to_string(options.max_tilt_deg));
  if (!(options.step_deg > 0.0 && options.step_deg <= 10.0))
    throw InputError("least_undercut_axis: step_deg must be in (0, 10], got " + std::to_string(options.step_deg));
  const Vec3 r = reference.normalized();
  const auto [e1, e2] = across(r);
  const double deg = kPi / 180.0;
  const double threshold = -std::sin(options.tolerance_deg * deg) - kVerticalSlack;

  // The directions, the reference first, then ring by ring outward (the order decides ties).
  struct Direction {
    Vec3 axis;
    double tilt_deg;
  };
  std::vector<Direction> directions{{r, 0.0}};
  const int rings = static_cast<int>(std::floor(options.max_tilt_deg / options.step_deg + 1e-9));
  for (int k = 1; k <= rings; ++k) {
    const double tilt = k * options.step_deg;
    const int around = std::max(6, static_cast<int>(std::ceil(360.0 * std::sin(tilt * deg) / options.step_deg)));
    for (int j = 0; j < around; ++j) {
      const double phi = 2.0 * kPi * j / around;
      const Vec3 d = std::cos(tilt * deg) * r + std::sin(tilt * deg) * (std::cos(phi) * e1 + std::sin(phi) * e2);
      directions.push_back({d.normalized(), tilt});
    }
  }

  std::vector<Vec3> face_normal;
  std::vector<double> face_area;
  face_normals_and_areas(mesh, face_normal, face_area);
  std::vector<double> area(directions.size());
  parallel_for(
      static_cast<int>(directions.size()),
      [&](int i) { area[i] = area_facing_below(face_normal, face_area, directions[i].axis, threshold); }, 16);
  size_t best = 0;
  for (size_t i = 1; i < directions.size(); ++i)
    if (area[i] < area[best]) best = i;
  return {directions[best].axis, directions[best].tilt_deg, area[best]};
}

}  // namespace crownlink
