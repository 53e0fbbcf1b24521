#include <crownlink/core/exceptions.h>
#include <crownlink/design/initial_abutment.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/frame/classification.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/geometry/smoothing.h>
#include <crownlink/geometry/vertex_normals.h>

#include <algorithm>
#include <sstream>

namespace crownlink {

AbutmentScale abutment_scale(const LocalBox& box, double d_axial, double d_occlusion, InitialScaling scaling) {
  const Vec3 l = box.extent();
  const Vec3 d(d_axial, d_axial, d_occlusion);
  AbutmentScale s;
  for (int a = 0; a < 3; ++a) {
    if (!(l[a] > d[a])) {
      std::ostringstream msg;
      msg << "the tooth's box is " << l[a] << " mm along "
          << "XYZ"[a] << ", not more than " << (a == 2 ? "d_occlusion" : "d_axial") << " = " << d[a]
          << " mm: the abutment would vanish; choose " << (a == 2 ? "d_occlusion" : "d_axial") << " below " << l[a]
          << " mm (or check the landmarks)";
      throw InputError(msg.str());
    }
    s.paper[a] = (l[a] - d[a]) / l[a];  // Eq. 3.1
  }
  if (scaling != InitialScaling::PerSide) {  // Offset keeps the paper's factors for the linkage (Eq. 4.6)
    s.positive = s.negative = s.paper;
    return s;
  }
  // PerSide: each side of the box moves in by D, i.e. s = 1 − D / (distance of the side from O).
  for (int a = 0; a < 3; ++a) {
    const double hi = box.max[a], lo = -box.min[a];
    if (!(hi > d[a]) || (a < 2 && !(lo > d[a]))) {
      std::ostringstream msg;
      msg << "the frame origin is within " << d[a] << " mm of a side of the tooth's box along "
          << "XYZ"[a] << ": per-side scaling is impossible; check the landmarks or use \"initial_scaling\": \"paper\"";
      throw InputError(msg.str());
    }
    s.positive[a] = 1.0 - d[a] / hi;
    s.negative[a] = a < 2 ? 1.0 - d[a] / lo : 1.0;
  }
  return s;
}

std::vector<Vec3> scale_about_origin(const std::vector<Vec3>& crown, const LocalFrame& frame,
                                     const AbutmentScale& scale) {
  std::vector<Vec3> out(crown.size());
  for (size_t i = 0; i < crown.size(); ++i) {
    Vec3 l = frame.to_local(crown[i]);  // relative to O, so Eq. 3.2's (1 − s)·V_c term is implicit
    for (int a = 0; a < 3; ++a) l[a] *= l[a] >= 0 ? scale.positive[a] : scale.negative[a];
    out[i] = frame.to_world(l);
  }
  return out;
}

namespace {

/// The abutment's margin line (the crown's longest boundary loop, held fixed by the loop): each vertex
/// margin_line_depth() in from the crown's margin along the direction field (no 1 / cos: the crown ends
/// there, so its margin vertex is the nearest crown point), then smoothed along the loop: an inward
/// offset of a curve folds into swallowtails where the curve turns tighter than the depth.
void place_margin_line(const TriMesh& crown, const MeshTopology& topology, const std::vector<Vec3>& directions,
                       const DesignParams& params, std::vector<Vec3>& out) {
  const std::vector<int>& loop = topology.boundary_loops().front();
  const double depth = margin_line_depth(params.ranges);
  std::vector<Vec3> crown_line(loop.size()), line(loop.size());
  for (size_t k = 0; k < loop.size(); ++k) {
    crown_line[k] = crown.vertices[loop[k]];
    line[k] = crown_line[k] - depth * directions[loop[k]];
  }
  smooth_along_closed_polyline(crown_line, line, kMarginLineSmoothing);
  for (size_t k = 0; k < loop.size(); ++k) out[loop[k]] = line[k];
}

}  // namespace

std::vector<Vec3> offset_abutment(const TriMesh& crown, const MeshTopology& topology, const LocalFrame& frame,
                                  const LocalBox& box, const DesignParams& params) {
  const RegionLabels labels = classify_regions(crown, topology, frame, box, classify_options(params));
  // Depth D_axial / D_occlusion, meeting at the bound the two ranges share where the regions meet.
  const double edge = 0.5 * (params.ranges.axial.hi + params.ranges.occlusal.lo);
  std::vector<double> depth = ramped_region_field(crown, topology, labels, params.d_axial, params.d_occlusion,
                                                  std::min(edge, params.d_occlusion), std::max(edge, params.d_axial),
                                                  ThicknessSolveOptions{}.boundary_ramp);
  const std::vector<Vec3> directions = smoothed_normal_field(crown, topology);
  const std::vector<Vec3> normals = vertex_normals(crown);
  // Along a direction at angle θ to the surface normal, depth D/cos θ leaves D of material (capped at 60°).
  for (size_t i = 0; i < depth.size(); ++i) depth[i] /= std::clamp(directions[i].dot(normals[i]), 0.5, 1.0);
  // Eq. 3.3 on the depth field, not on positions: smoothing positions fills the fissures (thin floors),
  // smoothing the depth keeps the anatomy and evens out the noise of the normals.
  const int nv = static_cast<int>(depth.size());
  std::vector<double> next(depth);
  for (int pass = 0; pass < params.abutment_smoothing_iterations; ++pass) {
    for (int v = 0; v < nv; ++v) {
      const auto nb = topology.neighbors(v);
      if (nb.empty()) continue;
      double sum = 0;
      for (int w : nb) sum += depth[w];
      next[v] = sum / static_cast<double>(nb.size());
    }
    std::swap(depth, next);
  }
  std::vector<Vec3> out(crown.vertices.size());
  for (int v = 0; v < nv; ++v) out[v] = crown.vertices[v] - depth[v] * directions[v];
  if (!topology.boundary_loops().empty()) place_margin_line(crown, topology, directions, params, out);
  return out;
}

TriMesh initial_abutment(const TriMesh& crown, const MeshTopology& topology, const LocalFrame& frame,
                         const LocalBox& box, const DesignParams& params) {
  if (params.initial_scaling == InitialScaling::Offset) {
    (void)abutment_scale(box, params.d_axial, params.d_occlusion, InitialScaling::Paper);  // the box must hold D
    return TriMesh{offset_abutment(crown, topology, frame, box, params), crown.faces};
  }
  const AbutmentScale scale = abutment_scale(box, params.d_axial, params.d_occlusion, params.initial_scaling);
  TriMesh abutment;
  abutment.faces = crown.faces;  // C' = C
  abutment.vertices = scale_about_origin(crown.vertices, frame, scale);
  std::vector<char> fixed(crown.vertices.size(), 0);
  if (!topology.boundary_loops().empty())
    for (int v : topology.boundary_loops().front()) fixed[v] = 1;
  SmoothOptions smooth_options;
  smooth_options.method = SmoothOptions::Method::Uniform;  // Eq. 3.3
  smooth_options.iterations = params.abutment_smoothing_iterations;
  smooth_options.lambda = 1.0;
  smooth(abutment.vertices, topology, smooth_options, fixed);
  return abutment;
}

}  // namespace crownlink
