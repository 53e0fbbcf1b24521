#include <crownlink/core/exceptions.h>
#include <crownlink/frame/tooth_frame.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

namespace crownlink {

namespace {

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

LocalBox local_bounding_box(const TriMesh& mesh, const LocalFrame& frame) {
  if (mesh.vertices.empty()) throw InputError("the mesh has no vertices; no bounding box");
  LocalBox box;
  box.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  for (const Vec3& v : mesh.vertices) {
    const Vec3 l = frame.to_local(v);
    box.min = box.min.cwiseMin(l);
    box.max = box.max.cwiseMax(l);
  }
  return box;
}

Vec3 surface_centroid(const TriMesh& mesh) {
  if (mesh.vertices.empty()) throw InputError("the mesh has no vertices; no centroid");
  Vec3 sum = Vec3::Zero();
  double area = 0.0;
  for (const Triangle& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  if (area > 0.0) return sum / area;
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : mesh.vertices) mean += v;
  return mean / static_cast<double>(mesh.vertices.size());
}

Vec3 margin_centroid(const TriMesh& mesh, const MeshTopology& topology) {
  assert(!topology.boundary_loops().empty());
  const auto& loop = topology.boundary_loops().front();
  Vec3 sum = Vec3::Zero();
  double length = 0.0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = mesh.vertices[loop[i]];
    const Vec3& b = mesh.vertices[loop[(i + 1) % loop.size()]];
    const double w = (b - a).norm();
    sum += w * 0.5 * (a + b);
    length += w;
  }
  if (length > 0.0) return sum / length;
  return mesh.vertices[loop.front()];
}

ToothFrame build_frame(const TriMesh& mesh, const MeshTopology& topology, const Landmarks& p,
                       const FrameOptions& options) {
  if (mesh.vertices.empty()) throw InputError("the mesh has no vertices; cannot build a frame");
  assert(topology.num_vertices() == mesh.num_vertices());
  for (int i = 0; i < 4; ++i)
    if (!p[i].allFinite()) throw InputError(std::string("landmark ") + Landmarks::name(i) + " is not a finite point");
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double d = (p[i] - p[j]).norm();
      if (d < options.min_landmark_distance)
        throw InputError(std::string("landmarks ") + Landmarks::name(i) + " and " + Landmarks::name(j) + " coincide (" +
                         fmt(d, 3) + " mm apart, need at least " + fmt(options.min_landmark_distance, 2) +
                         " mm); pick four distinct features");
    }
  const Vec3 ab = p.B - p.A, cd = p.D - p.C;
  const Vec3 u = ab.normalized(), w = cd.normalized();
  const double sin_angle = u.cross(w).norm();
  const double angle_deg = std::asin(std::min(1.0, sin_angle)) * 180.0 / std::numbers::pi;
  if (angle_deg < options.min_angle_deg)
    throw InputError("lines AB and CD are nearly parallel (" + fmt(angle_deg, 1) + " degrees, need at least " +
                     fmt(options.min_angle_deg, 1) +
                     "); A, B must lie across the tooth buccolingually and C, D mesiodistally");

  ToothFrame out;
  out.ab_cd_angle_deg = angle_deg;
  Vec3 z = u.cross(w) / sin_angle;  // step 2: gingival-to-occlusal direction, up to sign
  bool flipped = false;
  if (options.orientation == ZOrientation::Auto && !topology.boundary_loops().empty()) {
    const Vec3 margin = margin_centroid(mesh, topology);
    const Vec3 bulk = surface_centroid(mesh);
    const double along = (bulk - margin).dot(z);
    flipped = along < 0.0;
    out.z_reason = "open crown: Z points from the margin loop toward the crown's bulk (surface centroid " +
                   fmt(std::abs(along), 2) + " mm beyond the margin centroid along Z" +
                   (flipped ? ", so AB x CD was reversed)" : ", as AB x CD)");
    if (std::abs(along) < 0.05 * (bulk - margin).norm() || std::abs(along) < 1e-3)
      out.z_reason += "; the margin barely separates from the bulk along Z, so the sign is doubtful";
  } else {
    out.z_reason = topology.boundary_loops().empty() ? "closed mesh: Z = AB x CD in pick order"
                                                     : "Z = AB x CD in pick order (as requested)";
  }
  if (options.flip_z) {
    flipped = !flipped;
    out.z_reason += "; then flipped on request";
  }
  if (flipped) z = -z;
  out.z_flipped = flipped;

  // Step 4: X along AB (already ⟂ Z), Y = Z × X.
  LocalFrame& f = out.frame;
  f.x = u;
  f.z = z;
  f.y = z.cross(u);

  // Step 3: project C, D along Z into the plane through AB; intersect the projected line with AB.
  // In-plane solve of A + s·u = C' + t·w; (u × w)·z ≠ 0 because the angle check passed.
  const Vec3 c_proj = p.C - (p.C - p.A).dot(z) * z;
  const double denom = u.cross(w).dot(z);
  const double s = (c_proj - p.A).cross(w).dot(z) / denom;
  f.origin = p.A + s * u;
  out.line_gap = std::abs((p.C - p.A).dot(z));
  out.box = local_bounding_box(mesh, f);
  out.origin_in_box = (out.box.min.array() <= 0.0).all() && (out.box.max.array() >= 0.0).all();
  return out;
}

}  // namespace crownlink
