#include <crownlink/core/exceptions.h>
#include <crownlink/frame/auto_landmarks.h>
#include <crownlink/frame/classification.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/geometry/curvature.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>

namespace crownlink {

namespace {

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Makes a direction's sign independent of the eigen-solver: its largest component is positive.
Vec3 canonical_sign(const Vec3& d) {
  int i = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(d[k]) > std::abs(d[i])) i = k;
  return d[i] < 0 ? Vec3(-d) : d;
}

// The occlusal direction and a note on how it was found.
Vec3 occlusal_direction(const TriMesh& mesh, const MeshTopology& topology, std::vector<std::string>& notes) {
  const Vec3 bulk = surface_centroid(mesh);
  if (!topology.boundary_loops().empty()) {
    const auto& loop = topology.boundary_loops().front();
    Vec3 newell = Vec3::Zero();  // vector area of the margin polygon
    for (size_t i = 0; i < loop.size(); ++i)
      newell += mesh.vertices[loop[i]].cross(mesh.vertices[loop[(i + 1) % loop.size()]]);
    const Vec3 margin = margin_centroid(mesh, topology);
    const Vec3 toward_bulk = bulk - margin;
    if (newell.norm() > 1e-9) {
      Vec3 n = newell.normalized();
      if (n.dot(toward_bulk) < 0) n = -n;
      return n;
    }
    if (toward_bulk.norm() > 1e-9) {
      notes.emplace_back("the margin loop encloses no area; the occlusal direction is margin centroid -> bulk");
      return toward_bulk.normalized();
    }
  }
  // Closed mesh: no margin to go by. A crown is about as tall as wide, so this is a guess.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& v : mesh.vertices) cov += (v - bulk) * (v - bulk).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  notes.emplace_back(
      "the mesh has no margin loop: the occlusal direction is a guess (the shortest principal "
      "axis, sign arbitrary); check Z and flip it if needed");
  return canonical_sign(eig.eigenvectors().col(0));
}

// Vertex with the largest p·d among candidates.
int extreme(const TriMesh& mesh, const std::vector<int>& candidates, const Vec3& d) {
  int best = candidates.front();
  double value = -std::numeric_limits<double>::infinity();
  for (int v : candidates) {
    const double x = mesh.vertices[v].dot(d);
    if (x > value) {
      value = x;
      best = v;
    }
  }
  return best;
}

// The outline's principal axes seen along n (area-weighted, of the vertices projected on the plane
// normal to n): major first, each with a canonical sign.
std::pair<Vec3, Vec3> outline_axes(const TriMesh& mesh, const Vec3& n) {
  const auto area = mixed_voronoi_areas(mesh);
  const Vec3 u = n.unitOrthogonal(), w = n.cross(u);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double total = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    mean += area[v] * Eigen::Vector2d(mesh.vertices[v].dot(u), mesh.vertices[v].dot(w));
    total += area[v];
  }
  if (!(total > 0)) throw InputError("the mesh has no area; cannot place landmarks");
  mean /= total;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector2d q = Eigen::Vector2d(mesh.vertices[v].dot(u), mesh.vertices[v].dot(w)) - mean;
    cov += area[v] * q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Vec3 major = canonical_sign(eig.eigenvectors()(0, 1) * u + eig.eigenvectors()(1, 1) * w);
  const Vec3 minor = canonical_sign(n.cross(major));
  if (!(eig.eigenvalues()(0) > 1e-12 * total))
    throw InputError("the crown has no 2-D outline seen along its occlusal direction (it is a line or flat)");
  return {major, minor};
}

// The vertices a seed may be: interior vertices clear of the margin (a scan's jagged gum line sticks
// out sideways), or any interior vertex when none is (with a note).
std::vector<int> seed_candidates(const TriMesh& mesh, const MeshTopology& topology, const AutoOptions& options,
                                 std::vector<std::string>& notes) {
  const auto to_margin = distance_to_margin(mesh, topology);
  std::vector<int> candidates;
  for (double clearance : {options.margin_clearance, 0.0}) {
    for (int v = 0; v < mesh.num_vertices(); ++v)
      if (!topology.is_boundary_vertex(v) && !topology.vertex_faces(v).empty() && to_margin[v] > clearance)
        candidates.push_back(v);
    if (!candidates.empty()) break;
    notes.push_back("no vertex is " + fmt(options.margin_clearance, 1) +
                    " mm from the margin; seeds may sit on the margin");
  }
  if (candidates.empty()) throw InputError("the mesh has no interior vertex to place landmarks on");
  return candidates;
}

// The candidates' two extremes along ±d, level: Z = AB × CD tilts by the pair's height difference over its
// span (a molar's lingual contour sits ~1.5 mm above the buccal one: 8°), so both ends are taken at the
// pair's mean height (within ±level_band along n; 0: the plain extremes).
std::pair<Vec3, Vec3> level_pair(const TriMesh& mesh, const std::vector<int>& candidates, const Vec3& n, const Vec3& d,
                                 double level_band) {
  Vec3 plus = mesh.vertices[extreme(mesh, candidates, d)];
  Vec3 minus = mesh.vertices[extreme(mesh, candidates, -d)];
  if (!(level_band > 0)) return {plus, minus};
  const double level = 0.5 * (plus.dot(n) + minus.dot(n));
  std::vector<int> band;
  for (int v : candidates)
    if (std::abs(mesh.vertices[v].dot(n) - level) <= level_band) band.push_back(v);
  if (band.empty()) return {plus, minus};
  return {mesh.vertices[extreme(mesh, band, d)], mesh.vertices[extreme(mesh, band, -d)]};
}

// A seed (a vertex of the mesh) reported as picked without SEF's refinement.
SefResult unrefined_pick(const TriMesh& mesh, const GaussianCurvature& curvature, const Vec3& seed,
                         const SefOptions& sef) {
  SefResult r;
  const auto [foot, face] = closest_surface_point(mesh, seed);
  (void)face;
  r.foot = foot;
  r.seed = seed;
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (mesh.vertices[v] == seed) r.vertex = v;
  assert(r.vertex >= 0);
  r.point = seed;
  r.gaussian_curvature = curvature.k[r.vertex];
  r.criterion = sef.criterion;
  r.reason = "automatic seed, not refined";
  return r;
}

}  // namespace

const char* to_string(ToothKind kind) {
  return kind == ToothKind::Anterior ? "anterior" : "posterior";
}

AutoLandmarks auto_landmarks(const TriMesh& mesh, const MeshTopology& topology, const AutoOptions& options) {
  if (mesh.faces.empty()) throw InputError("the mesh has no triangles; cannot place landmarks");
  assert(topology.num_vertices() == mesh.num_vertices());
  AutoLandmarks out;
  const Vec3 n = occlusal_direction(mesh, topology, out.notes);
  out.occlusal = n;

  // Outline: area-weighted principal axes of the vertices projected along n.
  const auto [major, minor] = outline_axes(mesh, n);
  const std::vector<int> candidates = seed_candidates(mesh, topology, options, out.notes);

  // Heights along n measured from the margin centroid (from the lowest vertex on a closed mesh).
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  for (const Vec3& v : mesh.vertices) {
    lowest = std::min(lowest, v.dot(n));
    highest = std::max(highest, v.dot(n));
  }
  const bool open = !topology.boundary_loops().empty();
  const double base = open ? margin_centroid(mesh, topology).dot(n) : lowest;
  auto extent = [&](const Vec3& d) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& v : mesh.vertices) {
      lo = std::min(lo, v.dot(d));
      hi = std::max(hi, v.dot(d));
    }
    return hi - lo;
  };
  out.height = highest - lowest;
  const double major_width = extent(major), minor_width = extent(minor);

  // Cue 1: mean height of the two extreme points per axis.
  auto extremes_height = [&](const Vec3& d) {
    return 0.5 * (mesh.vertices[extreme(mesh, candidates, d)].dot(n) +
                  mesh.vertices[extreme(mesh, candidates, -d)].dot(n)) -
           base;
  };
  // Cue 2: mean height of the margin loop within ±30° sectors around ±d (the cervical line rises
  // proximally).
  auto margin_height = [&](const Vec3& d) {
    if (!open) return 0.0;
    const Vec3 centre = margin_centroid(mesh, topology);
    double sum = 0;
    int count = 0;
    for (int v : topology.boundary_loops().front()) {
      Vec3 r = mesh.vertices[v] - centre;
      r -= r.dot(n) * n;
      if (r.norm() < 1e-9) continue;
      if (std::abs(r.normalized().dot(d)) >= std::cos(std::numbers::pi / 6)) {
        sum += mesh.vertices[v].dot(n) - base;
        ++count;
      }
    }
    return count ? sum / count : 0.0;
  };
  const double ext_major = extremes_height(major), ext_minor = extremes_height(minor);
  const double mar_major = margin_height(major), mar_minor = margin_height(minor);
  // > 0: the major axis's features lie lower, so it is buccolingual.
  const double score = (ext_minor - ext_major) + (mar_minor - mar_major);

  const double width = std::max(major_width, minor_width);
  out.kind = out.height >= options.anterior_ratio * width ? ToothKind::Anterior : ToothKind::Posterior;
  bool major_is_bl = score > 0;
  if (std::abs(score) < options.ambiguity_mm) {
    major_is_bl = out.kind == ToothKind::Posterior;
    out.notes.push_back("buccolingual and mesiodistal sides differ little in height (" + fmt(score, 2) +
                        " mm); the tooth kind decided: " + std::string(to_string(out.kind)) + " -> " +
                        (major_is_bl ? "the longer" : "the shorter") +
                        " outline axis is buccolingual (right for upper molars and incisors, not for lower "
                        "molars); check X and Y");
  }
  out.bl_score = major_is_bl ? score : -score;
  if (out.bl_score >= options.ambiguity_mm && out.bl_score < 2.0 * options.ambiguity_mm + 0.1)
    out.notes.push_back("the buccolingual axis was told from the mesiodistal one by a small margin (" +
                        fmt(out.bl_score, 2) + " mm); check X and Y");
  const Vec3 bl = major_is_bl ? major : minor;
  out.bl_width = major_is_bl ? major_width : minor_width;
  out.md_width = major_is_bl ? minor_width : major_width;
  out.buccolingual = bl;
  out.mesiodistal = bl.cross(n);

  std::tie(out.seeds.A, out.seeds.B) = level_pair(mesh, candidates, n, bl, options.level_band);
  std::tie(out.seeds.D, out.seeds.C) = level_pair(mesh, candidates, n, out.mesiodistal, options.level_band);

  const auto curvature = gaussian_curvature(mesh, topology);
  for (int i = 0; i < 4; ++i) {
    SefOptions sef = options.sef;
    sef.label = std::string("the automatic seed for ") + Landmarks::name(i);
    out.picks[i] = options.refine ? pick_feature(mesh, topology, curvature, out.seeds[i], sef)
                                  : unrefined_pick(mesh, curvature, out.seeds[i], sef);
    out.points[i] = out.picks[i].point;
  }

  out.notes.push_back(std::string(to_string(out.kind)) + " tooth (height " + fmt(out.height, 1) + " mm, outline " +
                      fmt(out.bl_width, 1) + " x " + fmt(out.md_width, 1) +
                      " mm buccolingual x mesiodistal; buccolingual features " + fmt(out.bl_score, 2) +
                      " mm lower: extreme points " + fmt(major_is_bl ? ext_major : ext_minor, 2) + " vs " +
                      fmt(major_is_bl ? ext_minor : ext_major, 2) + " mm, margin sectors " +
                      fmt(major_is_bl ? mar_major : mar_minor, 2) + " vs " +
                      fmt(major_is_bl ? mar_minor : mar_major, 2) + " mm above the margin centroid)");
  out.notes.emplace_back(
      "automatic landmarks: shape alone cannot tell buccal from lingual or mesial from distal, "
      "so A/B and C/D may be swapped (X and Y then point the other way; Z is unaffected)");
  return out;
}

}  // namespace crownlink
