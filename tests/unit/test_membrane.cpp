// average_membrane: linear precision on a regular grid, the two-group run equal bit for bit to the one
// loop (its groups settle many passes apart; also at the pass cap), and its bad inputs.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/membrane.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <vector>

#include "test_helpers.h"

namespace crownlink {
namespace {

/// The membrane problem of the vertices `is_free` marks on a mesh, laid out as the thickness solve lays
/// it out: the free vertices first (in vertex order), then their fixed neighbours.
struct Problem {
  std::vector<Vec3> points;
  int free_count = 0;
  std::vector<int> first{0}, neighbours;
  std::vector<int> vertex;  // the mesh vertex of each point
};

Problem problem(const TriMesh& mesh, const std::function<bool(int)>& is_free) {
  const MeshTopology topology(mesh);
  Problem p;
  std::vector<int> slot(mesh.vertices.size(), -1);
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (is_free(v)) {
      slot[v] = static_cast<int>(p.vertex.size());
      p.vertex.push_back(v);
    }
  p.free_count = static_cast<int>(p.vertex.size());
  for (int k = 0; k < p.free_count; ++k) {
    for (int w : topology.neighbors(p.vertex[k])) {
      if (slot[w] < 0) {
        slot[w] = static_cast<int>(p.vertex.size());
        p.vertex.push_back(w);
      }
      p.neighbours.push_back(slot[w]);
    }
    p.first.push_back(static_cast<int>(p.neighbours.size()));
  }
  for (int v : p.vertex) p.points.push_back(mesh.vertices[v]);
  return p;
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(Vec3) * a.size()) == 0;
}

TEST(Membrane, ReproducesALinearFunctionOnARegularGrid) {
  // Interior vertices of a regular grid: each 1-ring is point-symmetric, so its mean of a linear
  // function is the function's value there, and the plane is what the passes settle on.
  const TriMesh g = test::grid(10.0, 20);
  auto plane = [](const Vec3& x) { return 0.3 * x.x() - 0.2 * x.y() + 1.0; };
  Problem p = problem(g, [&](int v) {
    const Vec3& x = g.vertices[v];
    return x.x() > 0.1 && x.x() < 9.9 && x.y() > 0.1 && x.y() < 9.9;
  });
  for (size_t k = 0; k < p.points.size(); ++k)
    p.points[k].z() = static_cast<int>(k) < p.free_count ? 0.0 : plane(p.points[k]);
  MembraneOptions o;
  o.settled = 1e-10;
  o.max_passes = 20000;
  const MembraneResult r = average_membrane(p.points, p.free_count, p.first, p.neighbours, o);
  EXPECT_LT(r.passes, o.max_passes);
  for (int k = 0; k < p.free_count; ++k) EXPECT_NEAR(p.points[k].z(), plane(p.points[k]), 1e-6) << "point " << k;
  // x and y did not move: every 1-ring's mean is its centre.
  for (int k = 0; k < p.free_count; ++k)
    EXPECT_NEAR((p.points[k] - g.vertices[p.vertex[k]]).head<2>().norm(), 0.0, 1e-9);
}

/// Three free patches of a grid, apart from each other, with fixed heights around them; the big one
/// starts far from its membrane and the others near it, so they settle many passes apart.
Problem three_patches() {
  const TriMesh g = test::grid(30.0, 60);
  auto in = [](const Vec3& x, double x0, double x1, double y0, double y1) {
    return x.x() > x0 && x.x() < x1 && x.y() > y0 && x.y() < y1;
  };
  Problem p = problem(g, [&](int v) {
    const Vec3& x = g.vertices[v];
    return in(x, 1, 17, 1, 29) || in(x, 19, 29, 1, 12) || in(x, 19, 29, 14, 29);
  });
  for (size_t k = 0; k < p.points.size(); ++k) {
    Vec3& x = p.points[k];
    const bool is_free = static_cast<int>(k) < p.free_count;
    const double fixed_height = std::sin(0.3 * x.x()) * std::cos(0.2 * x.y());
    x.z() = is_free ? (x.x() < 18 ? 5.0 : 0.01 * std::sin(x.y())) : fixed_height;
  }
  return p;
}

TEST(Membrane, TwoGroupsGiveTheOneLoopsValuesBitForBit) {
  for (int cap : {3000, 7}) {
    const Problem p = three_patches();
    std::vector<Vec3> one = p.points, two = p.points;
    MembraneOptions serial, split;
    serial.max_threads = 1;
    serial.max_passes = split.max_passes = cap;
    split.max_threads = 2;
    split.min_parallel = 0;
    const MembraneResult a = average_membrane(one, p.free_count, p.first, p.neighbours, serial);
    const MembraneResult b = average_membrane(two, p.free_count, p.first, p.neighbours, split);
    EXPECT_EQ(a.groups, 1);
    EXPECT_EQ(b.groups, 2);
    EXPECT_EQ(a.passes, b.passes) << "cap " << cap;
    EXPECT_TRUE(same_bits(one, two)) << "cap " << cap;
    if (cap == 7) {
      EXPECT_EQ(a.passes, 7);
    } else {
      EXPECT_LT(a.passes, cap);  // settled
      EXPECT_GT(a.passes, 50);   // the big patch needed many passes
    }
    // The fixed points did not move.
    for (size_t k = static_cast<size_t>(p.free_count); k < p.points.size(); ++k) EXPECT_EQ(one[k], p.points[k]);
  }
}

TEST(Membrane, PointsWithoutNeighboursAndEmptyProblemsStay) {
  std::vector<Vec3> points = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  const std::vector<int> first = {0, 0}, none;
  const MembraneResult r = average_membrane(points, 1, first, none);
  EXPECT_EQ(r.passes, 1);  // a pass that moved nothing: settled
  EXPECT_EQ(points[0], Vec3(1, 2, 3));
  const std::vector<int> zero = {0};
  EXPECT_EQ(average_membrane(points, 0, zero, none).passes, 1);
  MembraneOptions no_passes;
  no_passes.max_passes = 0;
  const std::vector<int> one_first = {0, 1}, to_second = {1};
  EXPECT_EQ(average_membrane(points, 1, one_first, to_second, no_passes).passes, 0);
  EXPECT_EQ(points[0], Vec3(1, 2, 3));
  EXPECT_EQ(average_membrane(points, 1, one_first, to_second).passes, 2);  // moved, then settled
  EXPECT_EQ(points[0], Vec3(4, 5, 6));
}

TEST(Membrane, BadInputsAreInputErrors) {
  std::vector<Vec3> points(3, Vec3::Zero());
  const std::vector<int> first = {0, 1}, neighbours = {2};
  EXPECT_THROW(average_membrane(points, 2, first, neighbours), InputError);  // ranges for one free point
  EXPECT_THROW(average_membrane(points, 4, std::vector<int>(5, 0), neighbours), InputError);  // more free than points
  EXPECT_THROW(average_membrane(points, 1, std::vector<int>{0, 1}, std::vector<int>{3}), InputError);  // no point 3
  EXPECT_THROW(average_membrane(points, 1, std::vector<int>{1, 1}, neighbours), InputError);           // not from 0
  EXPECT_THROW(average_membrane(points, 2, std::vector<int>{0, 2, 1}, neighbours), InputError);        // falling
  MembraneOptions bad;
  bad.settled = 0.0;
  EXPECT_THROW(average_membrane(points, 1, first, neighbours, bad), InputError);
  bad = {};
  bad.max_passes = -1;
  EXPECT_THROW(average_membrane(points, 1, first, neighbours, bad), InputError);
  bad = {};
  bad.max_threads = -1;
  EXPECT_THROW(average_membrane(points, 1, first, neighbours, bad), InputError);
}

}  // namespace
}  // namespace crownlink
