#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/frame/classification.h>
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/geometry/vertex_normals.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

namespace crownlink {

Region classify_local_point(const Vec3& p, const LocalBox& box) {
  if (p.norm() < 1e-9) return Region::Axial;  // at O: the ray is undefined (see header)
  constexpr double inf = std::numeric_limits<double>::infinity();
  double t[3];
  for (int i = 0; i < 3; ++i) t[i] = p[i] > 0 ? box.max[i] / p[i] : p[i] < 0 ? box.min[i] / p[i] : inf;
  if (!(p.z() > 0)) return Region::Axial;  // a ray not rising never reaches the top face
  const double tz = t[2];
  const double t_other = std::min(t[0], t[1]);
  // The top face owns its rim: ties within a relative 1e-12 go to it.
  return tz <= t_other * (1.0 + 1e-12) ? Region::Occlusal : Region::Axial;
}

namespace {

/// The margin's segments in a bounding-box tree, for the nearest segment of a point: the same minimum of
/// the same per-segment formula as trying every segment (a minimum does not depend on the order), in
/// O(log segments) instead of O(segments) per vertex (732 segments on the molar refined to 250k).
class MarginSegments {
 public:
  MarginSegments(const TriMesh& mesh, const std::vector<int>& loop) {
    const size_t n = loop.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec3& a = mesh.vertices[loop[i]];
      const Vec3& b = mesh.vertices[loop[(i + 1) % n]];
      segments_.push_back({a, b - a});
      magnitude_ = std::max({magnitude_, a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff()});
    }
    std::vector<int> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
    build(order, 0, static_cast<int>(n));
    std::vector<Segment> sorted;
    sorted.reserve(n);
    for (int i : order) sorted.push_back(segments_[static_cast<size_t>(i)]);
    segments_ = std::move(sorted);
  }

  /// The smallest squared distance from p to a segment (the formula of the loop it replaces, exactly).
  double nearest2(const Vec3& p) const {
    double best = std::numeric_limits<double>::infinity();
    // A box is skipped only when farther than the best by more than any rounding of the two distances.
    const double slack = 1e-9 * (1.0 + magnitude_ + p.cwiseAbs().maxCoeff());
    auto farther = [&](double box2) {
      if (!(best < std::numeric_limits<double>::infinity())) return false;
      const double reach = std::sqrt(best) + slack;
      return box2 > reach * reach;
    };
    struct Entry {
      int node;
      double box2;  // the node's box's squared distance from p, worked out once when it was pushed
    };
    Entry stack[64];
    int top = 0;
    stack[top++] = {0, 0.0};
    while (top > 0) {
      const Entry entry = stack[--top];
      if (farther(entry.box2)) continue;
      const Node& node = nodes_[static_cast<size_t>(entry.node)];
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i)
          best = std::min(best, squared_distance(p, segments_[static_cast<size_t>(i)]));
        continue;
      }
      const Entry l{node.left, nodes_[static_cast<size_t>(node.left)].box.squaredExteriorDistance(p)};
      const Entry r{node.right, nodes_[static_cast<size_t>(node.right)].box.squaredExteriorDistance(p)};
      const bool left_first = l.box2 <= r.box2;
      assert(top + 2 <= 64);
      stack[top++] = left_first ? r : l;  // the nearer child is popped first
      stack[top++] = left_first ? l : r;
    }
    return best;
  }

  /// sqrt(nearest2(p)) <= radius, decided as that comparison decides it (each segment's sqrt(d2) against
  /// radius: the same answer, as the square root does not change the order), ending at the first segment
  /// within reach: a vertex far from the margin is decided at the boxes near the root.
  bool within(const Vec3& p, double radius) const {
    const double slack = 1e-9 * (1.0 + magnitude_ + p.cwiseAbs().maxCoeff());
    const double reach2 = (radius + slack) * (radius + slack);
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[static_cast<size_t>(stack[--top])];
      if (node.box.squaredExteriorDistance(p) > reach2) continue;
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i)
          if (std::sqrt(squared_distance(p, segments_[static_cast<size_t>(i)])) <= radius) return true;
        continue;
      }
      assert(top + 2 <= 64);
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
    return false;
  }

 private:
  struct Segment {
    Vec3 a, ab;  // from a to a + ab
  };
  /// |p - the nearest point of g|^2, mm^2: the one formula both searches use (and the loop they replace).
  static double squared_distance(const Vec3& p, const Segment& g) {
    const double len2 = g.ab.squaredNorm();
    const double s = len2 > 0 ? std::clamp((p - g.a).dot(g.ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (g.a + s * g.ab)).squaredNorm();
  }
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // a leaf's segments in segments_ (after the build's reordering)
  };
  static constexpr int kLeafSize = 8;

  /// Builds the node of order[begin, end) (median split along its boxes' widest axis); returns its index.
  int build(std::vector<int>& order, int begin, int end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Eigen::AlignedBox3d box, centres;
    for (int i = begin; i < end; ++i) {
      const Segment& g = segments_[static_cast<size_t>(order[static_cast<size_t>(i)])];
      box.extend(g.a);
      box.extend(Vec3(g.a + g.ab));
      centres.extend(Vec3(g.a + 0.5 * g.ab));
    }
    nodes_[static_cast<size_t>(id)].box = box;
    if (end - begin <= kLeafSize) {
      nodes_[static_cast<size_t>(id)].first = begin;
      nodes_[static_cast<size_t>(id)].count = end - begin;
      return id;
    }
    int axis = 0;
    centres.sizes().maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](int x, int y) {
      const Segment &gx = segments_[static_cast<size_t>(x)], &gy = segments_[static_cast<size_t>(y)];
      return (2.0 * gx.a[axis] + gx.ab[axis]) < (2.0 * gy.a[axis] + gy.ab[axis]);
    });
    const int left = build(order, begin, mid);
    const int right = build(order, mid, end);
    nodes_[static_cast<size_t>(id)].left = left;
    nodes_[static_cast<size_t>(id)].right = right;
    // A leaf's first index refers to `order`; the constructor reorders the segments the same way.
    return id;
  }

  std::vector<Segment> segments_;
  std::vector<Node> nodes_;
  double magnitude_ = 0.0;  // the largest coordinate, for the rounding slack
};

}  // namespace

std::vector<double> distance_to_margin(const TriMesh& mesh, const MeshTopology& topology) {
  const int nv = mesh.num_vertices();
  std::vector<double> dist(static_cast<size_t>(nv), std::numeric_limits<double>::infinity());
  if (topology.boundary_loops().empty()) return dist;
  const MarginSegments margin(mesh, topology.boundary_loops().front());
  parallel_for(
      nv, [&](int v) { dist[v] = std::sqrt(margin.nearest2(mesh.vertices[v])); }, 256);
  return dist;
}

std::vector<char> within_margin(const TriMesh& mesh, const MeshTopology& topology, double radius) {
  const int nv = mesh.num_vertices();
  std::vector<char> within(static_cast<size_t>(nv), 0);
  if (topology.boundary_loops().empty()) return within;
  const MarginSegments margin(mesh, topology.boundary_loops().front());
  parallel_for(
      nv, [&](int v) { within[v] = margin.within(mesh.vertices[v], radius) ? 1 : 0; }, 256);
  return within;
}

RegionLabels classify_regions(const TriMesh& mesh, const MeshTopology& topology, const LocalFrame& frame,
                              const LocalBox& box, const ClassifyOptions& options) {
  if (topology.num_vertices() != mesh.num_vertices())
    throw InputError("classify_regions: the topology has " + std::to_string(topology.num_vertices()) +
                     " vertices but the mesh " + std::to_string(mesh.num_vertices()));
  if (!(options.margin_band >= 0) || !std::isfinite(options.margin_band))
    throw InputError("margin_band must be a non-negative number of mm");
  if (!(options.transition_band >= 0) || !std::isfinite(options.transition_band))
    throw InputError("transition_band must be a non-negative number of mm");
  if (!(options.steep_occlusal_angle > 0 && options.steep_occlusal_angle <= 180))
    throw InputError("steep_occlusal_angle must be in (0, 180] degrees");
  static const char* axis_names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    if (!(box.max[i] - box.min[i] >= 1e-6) || !std::isfinite(box.max[i] - box.min[i]))
      throw InputError(std::string("the frame's bounding box has no extent along ") + axis_names[i] +
                       ": the mesh is flat there, so its vertices cannot be classified occlusal or axial");
  RegionLabels labels;
  const int nv = mesh.num_vertices();
  labels.region.resize(static_cast<size_t>(nv));
  for (int v = 0; v < nv; ++v) labels.region[v] = classify_local_point(frame.to_local(mesh.vertices[v]), box);
  labels.in_margin_band = within_margin(mesh, topology, options.margin_band);
  if (options.steep_occlusal_angle < 180) {
    const std::vector<Vec3> normals = vertex_normals(mesh);
    const Vec3 z = frame.dir_to_world(Vec3::UnitZ());
    const double cos_max = std::cos(options.steep_occlusal_angle * M_PI / 180.0);
    for (int v = 0; v < nv; ++v)
      if (labels.region[v] == Region::Occlusal && normals[v].dot(z) < cos_max) labels.region[v] = Region::Axial;
  }
  if (options.transition_band > 0) {
    // Judged vertices (outside the margin band) of each region, and for each the nearest of the other's.
    std::vector<Vec3> points[2];
    for (int v = 0; v < nv; ++v)
      if (!labels.in_margin_band[v]) points[labels.region[v] == Region::Occlusal].push_back(mesh.vertices[v]);
    labels.in_transition_band.assign(static_cast<size_t>(nv), 0);
    if (!points[0].empty() && !points[1].empty()) {
      const PointIndex index[2] = {PointIndex(points[0]), PointIndex(points[1])};
      for (int v = 0; v < nv; ++v) {
        if (labels.in_margin_band[v]) continue;
        const int other = labels.region[v] == Region::Occlusal ? 0 : 1;
        labels.in_transition_band[v] = index[other].nearest(mesh.vertices[v]).distance <= options.transition_band;
      }
    }
  }
  return labels;
}

RegionCounts count_regions(const RegionLabels& labels) {
  RegionCounts c;
  for (Region r : labels.region) (r == Region::Occlusal ? c.occlusal : c.axial)++;
  for (char m : labels.in_margin_band) c.margin += m ? 1 : 0;
  for (char m : labels.in_transition_band) c.transition += m ? 1 : 0;
  return c;
}

}  // namespace crownlink
