#include <crownlink/core/exceptions.h>
#include <crownlink/frame/sef.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/edge_geodesic.h>

#include <Eigen/Geometry>

#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace crownlink {

namespace {

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string fmt_g(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// Index of the largest score; ties go to the lowest vertex index (deterministic).
size_t argmax(const std::vector<double>& score, const std::vector<int>& region) {
  size_t best = 0;
  for (size_t i = 1; i < region.size(); ++i)
    if (score[i] > score[best] || (score[i] == score[best] && region[i] < region[best])) best = i;
  return best;
}

// Unit area-weighted mean normal of the faces touching the disc's vertices (each face once); zero when
// they cancel. `mark` is #V scratch, left all 0.
Vec3 mean_normal(const TriMesh& mesh, const MeshTopology& topology, const std::vector<std::pair<int, double>>& disc,
                 std::vector<char>& mark) {
  Vec3 normal = Vec3::Zero();
  for (const auto& [v, d] : disc) mark[v] = 1;
  for (const auto& [v, d] : disc)
    for (int fi : topology.vertex_faces(v)) {
      const Triangle& f = mesh.faces[fi];
      int owner = -1;  // count a face at its lowest-indexed disc corner only
      for (int c : f)
        if (mark[c] && (owner < 0 || c < owner)) owner = c;
      if (owner != v) continue;
      normal += (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    }
  for (const auto& [v, d] : disc) mark[v] = 0;
  const double n = normal.norm();
  return n > 0 ? Vec3(normal / n) : Vec3(Vec3::Zero());
}

}  // namespace

const char* to_string(SefCriterion criterion) {
  switch (criterion) {
    case SefCriterion::RawGaussian:
      return "raw-gaussian";
    case SefCriterion::SmoothedGaussian:
      return "smoothed-gaussian";
    case SefCriterion::NormalPeak:
      return "normal-peak";
  }
  return "unknown";
}

std::pair<Vec3, int> closest_surface_point(const TriMesh& mesh, const Vec3& p) {
  if (mesh.faces.empty()) throw InputError("the mesh has no triangles to pick on");
  double best = std::numeric_limits<double>::infinity();
  Vec3 best_point = Vec3::Zero();
  int best_face = -1;
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    const Triangle& f = mesh.faces[fi];
    const TrianglePoint q = closest_point_on_triangle(p, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
    if (q.squared_distance < best) {
      best = q.squared_distance;
      best_point = q.point;
      best_face = fi;
    }
  }
  assert(best_face >= 0);
  return {best_point, best_face};
}

SefResult pick_feature(const TriMesh& mesh, const MeshTopology& topology, const Vec3& seed, const SefOptions& options) {
  return pick_feature(mesh, topology, gaussian_curvature(mesh, topology), seed, options);
}

SefResult pick_feature(const TriMesh& mesh, const MeshTopology& topology, const GaussianCurvature& curvature,
                       const Vec3& seed, const SefOptions& options) {
  const int nv = mesh.num_vertices();
  if (mesh.faces.empty()) throw InputError("cannot pick " + options.label + ": the mesh has no triangles");
  if (!seed.allFinite()) throw InputError(options.label + " is not a finite point");
  if (!(options.radius > 0) || !std::isfinite(options.radius))
    throw InputError("the SEF radius must be a positive number of mm, got " + fmt_g(options.radius));
  assert(topology.num_vertices() == nv && static_cast<int>(curvature.k.size()) == nv);

  SefResult r;
  r.criterion = options.criterion;
  r.seed = seed;
  const auto [foot, face] = closest_surface_point(mesh, seed);
  r.foot = foot;
  r.seed_distance = (seed - foot).norm();
  if (r.seed_distance > options.radius)
    throw InputError(options.label + " is " + fmt(r.seed_distance, 1) + " mm from the surface; click within " +
                     fmt_g(options.radius) + " mm");

  // The fuzzy region: geodesic disc around the foot, entered through the corners of its triangle.
  EdgeGeodesic geodesic(mesh, topology);
  std::vector<std::pair<int, double>> sources;
  for (int c : mesh.faces[face]) sources.emplace_back(c, (mesh.vertices[c] - foot).norm());
  std::vector<int> region;
  for (const auto& [v, d] : geodesic.ball(sources, options.radius))
    if (!topology.is_boundary_vertex(v) && !topology.vertex_faces(v).empty()) region.push_back(v);
  r.region_vertices = static_cast<int>(region.size());
  if (region.empty())
    throw InputError("no interior vertex lies within " + fmt_g(options.radius) + " mm of " + options.label +
                     " (it is at the open margin or on a tiny piece); click on the crown's surface");

  std::vector<double> score(region.size(), 0.0);
  switch (options.criterion) {
    case SefCriterion::RawGaussian:
      for (size_t i = 0; i < region.size(); ++i) score[i] = std::abs(curvature.k[region[i]]);
      break;
    case SefCriterion::SmoothedGaussian: {
      const auto smoothed = smooth_vertex_field(mesh, topology, curvature.k, curvature.area,
                                                SmoothFieldOptions{options.smoothing_radius}, region);
      for (size_t i = 0; i < region.size(); ++i) score[i] = std::abs(smoothed[region[i]]);
      break;
    }
    case SefCriterion::NormalPeak: {
      // The extreme along the mean normal of a disc around the current pick, iterated: a disc centred
      // off the bump tilts its mean normal toward the seed, re-centring removes that bias. Candidates
      // stay in the fuzzy region; the apex of a symmetric bump is a fixed point.
      std::vector<char> in_disc(static_cast<size_t>(nv), 0);
      std::vector<std::pair<int, double>> disc = geodesic.ball(sources, options.radius);
      int pick = -1;
      for (int iteration = 0; iteration < 8; ++iteration) {
        const Vec3 normal = mean_normal(mesh, topology, disc, in_disc);
        if (!(normal.norm() > 0))
          throw InputError("the surface around " + options.label +
                           " has no defined normal (it folds onto itself); click elsewhere");
        for (size_t i = 0; i < region.size(); ++i) score[i] = (mesh.vertices[region[i]] - foot).dot(normal);
        const int next = region[argmax(score, region)];
        if (next == pick) break;
        pick = next;
        disc = geodesic.ball({{pick, 0.0}}, options.radius);
      }
      break;
    }
  }
  const size_t best = argmax(score, region);

  r.vertex = region[best];
  r.point = mesh.vertices[r.vertex];
  r.gaussian_curvature = curvature.k[r.vertex];
  r.score = score[best];
  const std::string where = " among " + std::to_string(region.size()) + " vertices within " + fmt_g(options.radius) +
                            " mm (geodesic) of " + options.label;
  switch (options.criterion) {
    case SefCriterion::RawGaussian:
      r.reason = "largest |K| = " + fmt_g(r.score) + " /mm²" + where;
      break;
    case SefCriterion::SmoothedGaussian:
      r.reason =
          "largest |K| averaged over " + fmt_g(options.smoothing_radius) + " mm = " + fmt_g(r.score) + " /mm²" + where;
      break;
    case SefCriterion::NormalPeak:
      r.reason = "sticks out most along the region's mean normal (" + fmt(r.score, 3) + " mm)" + where;
      break;
  }
  return r;
}

}  // namespace crownlink
