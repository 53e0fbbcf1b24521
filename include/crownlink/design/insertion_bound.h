#pragma once
/// @file insertion_bound.h
/// How thin an abutment that the crown can be seated on can make the crown at a vertex: thickness_bound.h
/// with a path of insertion. A crown slides onto its abutment along −axis, so the abutment may have no
/// undercut along the axis; with walls converging by a taper τ it contains, below each of its points,
/// the downward cone of half-angle τ around −axis (for τ = 0, the downward ray). So an abutment point p
/// must see no minimum ball B(c_k, lo_k) in its downward cone, not just lie outside the balls. Those
/// points are the ones below a height field over the plane across the axis, the shadow floor: the
/// lowest height at each place from which the downward cone meets a ball. The least thickness at crown
/// vertex c is then the distance from c to the nearest point inside the crown below the floor.
/// docs/open-decisions.md section 3 asks whether a path of insertion is a requirement; this measures
/// what it would cost.
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// Options of least_insertable_thickness().
struct InsertionBoundOptions {
  double taper_deg = 0.0;      ///< the walls' convergence τ, degrees per wall, in [0, 30)
  double grid_step = 0.05;     ///< spacing of the shadow floor's columns, mm, in [0.005, 1]
  double search_radius = 5.0;  ///< columns farther than this (mm, across the axis) are not searched, in (0, 50]
};

/// For each vertex j in `vertices`: the distance from c_j to the nearest point inside `crown` (negative
/// signed distance; the open crown, faces counter-clockwise seen from outside) that lies on a column of
/// the grid and below the shadow floor of the balls B(c_k, lower[k]) (k with a finite lower bound),
/// along unit(`axis`) with options.taper_deg (see the file comment), mm; +inf when there is none within
/// options.search_radius. Each column's floor is exact, so every answer is the distance to a point an
/// insertable abutment may reach: an upper bound of the true least, within about grid_step / 2 of it.
/// A closed crown gets +inf everywhere (no downward ray leaves it). Cost: the floor from a pass over each
/// ball's footprint (both cores, in bands of rows), then per vertex a best-first search: the columns'
/// points wait in a heap by their distance until no column left can be nearer, and only points nearer
/// than the answer get a side test (an exact signed distance). The vertices are searched in space order,
/// each search pruned by its neighbour's answer and done again unpruned when that finds nothing, so an
/// answer does not depend on which other vertices are asked (bundled molar, every vertex: 0.84 s where
/// testing every column nearer than the best so far took 5.5 s).
/// @throws InputError when `lower` is not #V long, a vertex index is out of range, the axis is zero or
/// not finite, or an option is outside its range.
[[nodiscard]] std::vector<double> least_insertable_thickness(const TriMesh& crown, const MeshTopology& topology,
                                                             std::span<const double> lower, const Vec3& axis,
                                                             std::span<const int> vertices,
                                                             const InsertionBoundOptions& options = {});

}  // namespace crownlink
