// Exact closest point on a triangle (Ericson) and on a triangle mesh (a bounding-volume hierarchy over the
// triangles, refitted when the vertices move, with hint seeds). See docs/algorithms/thickness.md for the
// exactness argument.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/geometry/closest_point.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <numeric>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include "wide_tree.h"

// Without AVX, GCC notes that passing 32-byte vectors by value changes the ABI. That matters for functions
// called across translation units; here only local lambdas pass them (closest_points_on_triangles,
// triangle_cylinders4), and GCC reports it at the end of the file, so the note is off for the whole file.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace crownlink {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Closest point on segment [a, b]; barycentrics written into slots (ia, ib) of a zero vector.
TrianglePoint closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, int ia, int ib) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  TrianglePoint r;
  r.barycentric = Vec3::Zero();
  if (t <= 0.0) {
    r.point = a;
    r.barycentric[ia] = 1.0;
  } else if (t >= 1.0) {
    r.point = b;
    r.barycentric[ib] = 1.0;
  } else {
    r.point = a + t * ab;
    r.barycentric[ia] = 1.0 - t;
    r.barycentric[ib] = t;
  }
  r.squared_distance = (p - r.point).squaredNorm();
  return r;
}

TrianglePoint make(const Vec3& p, const Vec3& q, double u, double v, double w) {
  return {q, Vec3(u, v, w), (p - q).squaredNorm()};
}

}  // namespace

double triangle_covering_radius(const Vec3& pa, const Vec3& pb, const Vec3& pc) {
  double e[3] = {(pb - pc).norm(), (pc - pa).norm(), (pa - pb).norm()};
  std::sort(e, e + 3);
  const double a = e[0], b = e[1], c = e[2];             // c longest
  const double area2 = (pb - pa).cross(pc - pa).norm();  // twice the area
  double h = 0.5 * c;
  if (area2 > 0.0) {
    if (a * a + b * b >= c * c) {
      h = a * b * c / (2.0 * area2);  // circumradius abc / (4 area)
    } else {
      const double d1 = b * b + c * c - a * a, d2 = a * a + c * c - b * b;
      h = std::max(d1 > 0.0 ? b * b * c / d1 : c, d2 > 0.0 ? a * a * c / d2 : c);
    }
  }
  if (!std::isfinite(h)) h = c;
  return std::min(h * (1.0 + 1e-9), c);
}

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  // Degenerate (zero-area) triangle: it is the union of its edges.
  const double area2 = ab.cross(ac).squaredNorm();
  const double scale = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  if (!(area2 > 1e-24 * scale * scale)) {
    TrianglePoint best = closest_on_segment(p, a, b, 0, 1);
    for (const TrianglePoint& r : {closest_on_segment(p, b, c, 1, 2), closest_on_segment(p, c, a, 2, 0)})
      if (r.squared_distance < best.squared_distance) best = r;
    return best;
  }

  // Ericson, Real-Time Collision Detection, 5.1.5: find the Voronoi region of p.
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return make(p, a, 1, 0, 0);  // vertex region A

  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return make(p, b, 0, 1, 0);  // vertex region B

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // edge region AB
    const double v = d1 / (d1 - d3);
    return make(p, a + v * ab, 1.0 - v, v, 0.0);
  }

  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return make(p, c, 0, 0, 1);  // vertex region C

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // edge region AC
    const double w = d2 / (d2 - d6);
    return make(p, a + w * ac, 1.0 - w, 0.0, w);
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {  // edge region BC
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return make(p, b + w * bc, 0.0, 1.0 - w, w);
  }

  // Face region.
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return make(p, a + v * ab + w * ac, 1.0 - v - w, v, w);
}

void closest_points_on_triangles(const Vec3& p, const double* const corners[4], int count, TrianglePoint out[4]) {
  assert(count >= 1 && count <= 4);
  // Four lanes as a GCC/Clang vector: lane-wise IEEE arithmetic and compares, selection by blends.
  using Lanes = double __attribute__((vector_size(32)));
  using Mask = std::int64_t __attribute__((vector_size(32)));  // a lane's test: all ones or zero
  // Corner k of lane l; unused lanes repeat lane 0 (their results are not read).
  auto load = [&](int k, int axis) {
    Lanes x;
    for (int l = 0; l < 4; ++l) x[l] = corners[l < count ? l : 0][3 * k + axis];
    return x;
  };
  const Lanes ax = load(0, 0), ay = load(0, 1), az = load(0, 2);
  const Lanes bx = load(1, 0), by = load(1, 1), bz = load(1, 2);
  const Lanes cx = load(2, 0), cy = load(2, 1), cz = load(2, 2);
  const Lanes px = Lanes{} + p.x(), py = Lanes{} + p.y(), pz = Lanes{} + p.z();
  const Lanes zero = Lanes{}, one = Lanes{} + 1.0;
  // Eigen sums a 3-vector's dot product and squared norm left to right: (x0 + x1) + x2.
  auto dot = [](const Lanes& ux, const Lanes& uy, const Lanes& uz, const Lanes& vx, const Lanes& vy,
                const Lanes& vz) -> Lanes { return (ux * vx + uy * vy) + uz * vz; };
  const Lanes abx = bx - ax, aby = by - ay, abz = bz - az;
  const Lanes acx = cx - ax, acy = cy - ay, acz = cz - az;
  const Lanes bcx = cx - bx, bcy = cy - by, bcz = cz - bz;
  // The scalar function's degenerate test (Eigen's cross product, squared norms, the largest edge): such
  // lanes are handed to it below.
  const Lanes nx = aby * acz - abz * acy, ny = abz * acx - abx * acz, nz = abx * acy - aby * acx;
  const Lanes area2 = dot(nx, ny, nz, nx, ny, nz);
  const Lanes ab2 = dot(abx, aby, abz, abx, aby, abz), ac2 = dot(acx, acy, acz, acx, acy, acz),
              bc2 = dot(bcx, bcy, bcz, bcx, bcy, bcz);
  Lanes scale = ab2 > ac2 ? ab2 : ac2;
  scale = bc2 > scale ? bc2 : scale;
  const Mask flat = !(area2 > 1e-24 * scale * scale);

  const Lanes apx = px - ax, apy = py - ay, apz = pz - az;
  const Lanes bpx = px - bx, bpy = py - by, bpz = pz - bz;
  const Lanes cpx = px - cx, cpy = py - cy, cpz = pz - cz;
  const Lanes d1 = dot(abx, aby, abz, apx, apy, apz), d2 = dot(acx, acy, acz, apx, apy, apz);
  const Lanes d3 = dot(abx, aby, abz, bpx, bpy, bpz), d4 = dot(acx, acy, acz, bpx, bpy, bpz);
  const Lanes d5 = dot(abx, aby, abz, cpx, cpy, cpz), d6 = dot(acx, acy, acz, cpx, cpy, cpz);
  const Lanes vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;

  // Every region's parameters (a division by zero lands only in lanes of other regions).
  const Lanes ab_v = d1 / (d1 - d3);                       // edge AB
  const Lanes ac_w = d2 / (d2 - d6);                       // edge AC
  const Lanes bc_w = (d4 - d3) / ((d4 - d3) + (d5 - d6));  // edge BC
  const Lanes denom = one / (va + vb + vc);                // face
  const Lanes face_v = vb * denom, face_w = vc * denom;
  // The face's point, then each region in the reverse of the scalar function's order of tests, so that the
  // first region whose test holds is the one a lane keeps.
  Lanes qx = (ax + face_v * abx) + face_w * acx, qy = (ay + face_v * aby) + face_w * acy,
        qz = (az + face_v * abz) + face_w * acz;
  Lanes u = (one - face_v) - face_w, v = face_v, w = face_w;
  auto pick = [&](const Mask& in, const Lanes& rx, const Lanes& ry, const Lanes& rz, const Lanes& ru, const Lanes& rv,
                  const Lanes& rw) {
    qx = in ? rx : qx;
    qy = in ? ry : qy;
    qz = in ? rz : qz;
    u = in ? ru : u;
    v = in ? rv : v;
    w = in ? rw : w;
  };
  pick((va <= 0.0) & ((d4 - d3) >= 0.0) & ((d5 - d6) >= 0.0), bx + bc_w * bcx, by + bc_w * bcy, bz + bc_w * bcz, zero,
       one - bc_w, bc_w);  // edge BC
  pick((vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0), ax + ac_w * acx, ay + ac_w * acy, az + ac_w * acz, one - ac_w, zero,
       ac_w);                                                   // edge AC
  pick((d6 >= 0.0) & (d5 <= d6), cx, cy, cz, zero, zero, one);  // corner C
  pick((vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0), ax + ab_v * abx, ay + ab_v * aby, az + ab_v * abz, one - ab_v, ab_v,
       zero);                                                    // edge AB
  pick((d3 >= 0.0) & (d4 <= d3), bx, by, bz, zero, one, zero);   // corner B
  pick((d1 <= 0.0) & (d2 <= 0.0), ax, ay, az, one, zero, zero);  // corner A
  const Lanes ex = px - qx, ey = py - qy, ez = pz - qz;
  const Lanes dist2 = dot(ex, ey, ez, ex, ey, ez);
  for (int l = 0; l < count; ++l) {
    if (flat[l] != 0) {
      const double* c = corners[l];
      out[l] = closest_point_on_triangle(p, Vec3(c[0], c[1], c[2]), Vec3(c[3], c[4], c[5]), Vec3(c[6], c[7], c[8]));
      continue;
    }
    out[l].point = Vec3(qx[l], qy[l], qz[l]);
    out[l].barycentric = Vec3(u[l], v[l], w[l]);
    out[l].squared_distance = dist2[l];
  }
}

/// Per triangle its unit normal (Eigen's (x1 - x0).cross(x2 - x0).normalized(), zero when degenerate) and a
/// cylinder around its plane: centre c = the corners' mean, unit axis n = the normal (x when degenerate),
/// half-height tau and radius rho such that every point x of the triangle has |(x - c) . n| <= tau and a
/// lateral distance from the axis <= rho (a hair of slack against rounding), so that its distance from
/// p is a lower bound of the triangle's; as floats that still hold it (wide_tree::float_cylinder). Four
/// triangles at once in GCC/Clang vector lanes (corners[l][k]: corner k of lane l), each lane the IEEE
/// operations of the scalar formulas in their order (Eigen sums left to right), so the normal is
/// bit for bit Eigen's: the refit's cost was one long dependency chain of square roots per triangle.
struct TriangleCylinders4 {
  double normal[3][4];
  float c[3][4], n[3][4], tau[4], rho[4];
};
TriangleCylinders4 triangle_cylinders4(const Vec3* const corners[4][3]) {
  using Lanes = double __attribute__((vector_size(32)));
  using Mask = std::int64_t __attribute__((vector_size(32)));
  using Floats = float __attribute__((vector_size(16)));
  auto load = [&](int k, int axis) {
    Lanes x;
    for (int l = 0; l < 4; ++l) x[l] = (*corners[l][k])[axis];
    return x;
  };
  auto sqrt = [](Lanes x) {  // vsqrtpd: correctly rounded, as std::sqrt
    for (int l = 0; l < 4; ++l) x[l] = std::sqrt(x[l]);
    return x;
  };
  auto abs = [](const Lanes& x) {  // std::abs: the sign bit cleared
    Mask bits;
    std::memcpy(&bits, &x, sizeof bits);
    bits &= Mask{} + 0x7fffffffffffffffLL;
    Lanes r;
    std::memcpy(&r, &bits, sizeof r);
    return r;
  };
  auto max = [](const Lanes& x, const Lanes& y) -> Lanes { return x < y ? y : x; };  // std::max(x, y)
  auto dot = [](const Lanes& ux, const Lanes& uy, const Lanes& uz, const Lanes& vx, const Lanes& vy,
                const Lanes& vz) -> Lanes { return (ux * vx + uy * vy) + uz * vz; };
  auto round_up = [&](const Lanes& x) {  // wide_tree::round_up
    const Lanes up = max(x + (abs(x) * 0x1p-22 + 1e-30), Lanes{} - double{std::numeric_limits<float>::max()});
    return __builtin_convertvector(up, Floats);
  };
  const Lanes zero = Lanes{}, one = Lanes{} + 1.0;
  const Lanes x0[3] = {load(0, 0), load(0, 1), load(0, 2)};
  const Lanes x1[3] = {load(1, 0), load(1, 1), load(1, 2)};
  const Lanes x2[3] = {load(2, 0), load(2, 1), load(2, 2)};
  const Lanes ux = x1[0] - x0[0], uy = x1[1] - x0[1], uz = x1[2] - x0[2];
  const Lanes vx = x2[0] - x0[0], vy = x2[1] - x0[1], vz = x2[2] - x0[2];
  const Lanes nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const Lanes len = sqrt(dot(nx, ny, nz, nx, ny, nz));
  const Mask live = len > 0.0;
  const Lanes unit[3] = {live ? nx / len : zero, live ? ny / len : zero, live ? nz / len : zero};
  const Lanes axis[3] = {live ? unit[0] : one, live ? unit[1] : zero, live ? unit[2] : zero};
  Lanes centre[3];
  for (int k = 0; k < 3; ++k) centre[k] = ((x0[k] + x1[k]) + x2[k]) / 3.0;
  Lanes tau = zero, rho2 = zero;
  for (const Lanes* x : {x0, x1, x2}) {
    const Lanes ex = x[0] - centre[0], ey = x[1] - centre[1], ez = x[2] - centre[2];
    const Lanes z = dot(ex, ey, ez, axis[0], axis[1], axis[2]);
    tau = max(tau, abs(z));
    rho2 = max(rho2, dot(ex, ey, ez, ex, ey, ez) - z * z);
  }
  const Lanes pad = 1e-12 * (1.0 + max(max(abs(centre[0]), abs(centre[1])), abs(centre[2])));
  const Lanes btau = tau * (1.0 + 1e-9) + pad;
  const Lanes brho = sqrt(max(rho2, zero)) * (1.0 + 1e-9) + pad;
  // wide_tree::float_cylinder
  Lanes dc2 = zero, dn2 = zero, nn = zero;
  TriangleCylinders4 out{};
  for (int k = 0; k < 3; ++k) {
    const Floats fc = __builtin_convertvector(centre[k], Floats), fn = __builtin_convertvector(axis[k], Floats);
    const Lanes dc = centre[k] - __builtin_convertvector(fc, Lanes), dn = axis[k] - __builtin_convertvector(fn, Lanes);
    const Lanes fnd = __builtin_convertvector(fn, Lanes);
    dc2 += dc * dc;
    dn2 += dn * dn;
    nn += fnd * fnd;
    for (int l = 0; l < 4; ++l) {
      // NOLINTNEXTLINE(clang-analyzer-core.uninitialized.Assign): the analyzer takes a vector select for a branch
      out.normal[k][l] = unit[k][l];
      out.c[k][l] = fc[l];
      out.n[k][l] = fn[l];
    }
  }
  const Lanes dc = sqrt(dc2), dn = sqrt(dn2) + abs(sqrt(nn) - 1.0);
  const Lanes grow = dc + 3.0 * (sqrt(btau * btau + brho * brho) + dc) * dn;
  const Floats ftau = round_up((btau + grow) * (1.0 + 1e-7)), frho = round_up((brho + grow) * (1.0 + 1e-7));
  for (int l = 0; l < 4; ++l) {
    out.tau[l] = ftau[l];
    out.rho[l] = frho[l];
  }
  return out;
}

// ---- SurfaceDistance ------------------------------------------------------------------------------------

namespace {

// Triangles per leaf: the leaf's float bounds are one vectorized loop, and 32 per leaf made the exact
// thickness of the six teeth 4-14 % faster than 8 (fewer wide nodes per query); 16 and 48 less, 64 slower.
constexpr int kLeafSize = 32;
constexpr int kMaxDepth = 120;    // the traversal stack; a median split is log2(#F) deep
constexpr double kSlack = 1e-12;  // relative slack of every prune test (rounding)

/// A node of the triangle hierarchy (preorder: the left child follows its parent). Leaves hold the
/// triangle slots [first, first + count); internal nodes have count 0.
struct Node {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the box of the subtree's triangles
  // A cylinder holding them too (as a triangle's, triangle_cylinders4): much tighter than the box on a tilted, nearly
  // flat patch, which is what a query 1-2 mm off the surface sees all around its closest point.
  double c[3] = {0, 0, 0}, n[3] = {1, 0, 0}, tau = 0, rho = 0;
  int right = -1, first = 0, count = 0;
};

/// The query layout. The binary hierarchy (double, what the refit computes) is collapsed into 4-wide
/// nodes holding their children's bounds in float, structure of arrays, so that one visit bounds four
/// children in a few vector instructions and a node fits five cache lines instead of four nodes' eight.
/// Floats are rounded outward (boxes) or inflated (cylinders) so that they still hold what they bound,
/// and every comparison allows kFloatMargin for the rounding of the float arithmetic: a float bound is
/// never taken above the true distance.
struct alignas(64) WideNode {
  float lo[3][4], hi[3][4];                // the children's boxes
  float c[3][4], n[3][4], tau[4], rho[4];  // the children's cylinders
  int child[4];                            // >= 0: a wide node; -1: a leaf [first, first + count) or empty
  int first[4], count[4];
};

/// The triangles' cylinders in float, per slot (structure of arrays), plus kLeafSize slots of padding.
struct FloatTriBounds {
  std::vector<float> c[3], n[3], tau, rho;
  void resize(size_t n_slots) {
    for (int k = 0; k < 3; ++k) {
      c[k].resize(n_slots);
      n[k].resize(n_slots);
    }
    tau.resize(n_slots);
    rho.resize(n_slots);
  }
};

/// Relative allowance of a float bound for rounding, times (1 + the largest coordinate magnitude of
/// the mesh and the query): float's unit roundoff is 6e-8, the bounds take a dozen operations.
constexpr double kFloatMargin = 4e-6;

using wide_tree::float_cylinder;
using wide_tree::round_down;
using wide_tree::round_up;

/// Face indices in range (MeshTopology assumes it), else InputError.
void check_faces(const std::vector<Triangle>& faces, int nv) {
  for (size_t f = 0; f < faces.size(); ++f)
    for (int c : faces[f])
      if (c < 0 || c >= nv)
        throw InputError("SurfaceDistance: face " + std::to_string(f) + " has vertex index " + std::to_string(c) +
                         " out of range [0, " + std::to_string(nv) + ")");
}

const TriMesh& checked_faces(const TriMesh& mesh) {
  check_faces(mesh.faces, mesh.num_vertices());
  return mesh;
}

void check_finite(std::span<const Vec3> positions, const char* what) {
  for (size_t i = 0; i < positions.size(); ++i)
    if (!positions[i].allFinite())
      throw InputError(std::string(what) + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
}

}  // namespace

/// The triangle hierarchy (built once per connectivity, refitted by update()) and the lazily built
/// caches (vertex normals, kd-tree, edge statistics), each guarded by its flag and one mutex.
struct SurfaceDistance::Accel {
  std::vector<Node> nodes;
  std::vector<int> slot_face, face_slot;  // leaf order <-> face index
  FloatTriBounds fbounds;                 // per slot (float; the queries')
  std::vector<WideNode> wide;             // the query hierarchy (empty when the tree is one leaf)
  std::vector<int> wide_source;           // 4 per wide node: the binary node of each child (-1 empty)
  double magnitude = 0.0;                 // largest |coordinate| of the mesh at the last refit, mm
  std::vector<double> corners;            // per slot: the 3 corners, 9 doubles (mm), face order
  std::vector<int> unreferenced;          // vertices in no face (nearest-vertex candidates only)
  std::vector<Vec3> node_area;            // per node: twice its area-weighted normal (refit scratch)
  std::vector<int> leaves, inner;         // the leaf nodes and the internal nodes, each in preorder

  std::mutex mutex;
  std::atomic<bool> normals_ready{false}, index_ready{false}, stats_ready{false};
  std::vector<Vec3> vertex_normals;
  PointIndex index;
  double longest_edge = 0.0, allowance = 0.0;
  std::vector<int> long_faces;

  Accel() = default;
  /// Copies the hierarchy; the caches are rebuilt on demand.
  Accel(const Accel& o)
      : nodes(o.nodes),
        slot_face(o.slot_face),
        face_slot(o.face_slot),
        fbounds(o.fbounds),
        wide(o.wide),
        wide_source(o.wide_source),
        magnitude(o.magnitude),
        corners(o.corners),
        unreferenced(o.unreferenced),
        node_area(o.node_area),
        leaves(o.leaves),
        inner(o.inner) {}
  Accel& operator=(const Accel&) = delete;

  void invalidate() {
    normals_ready.store(false, std::memory_order_release);
    index_ready.store(false, std::memory_order_release);
    stats_ready.store(false, std::memory_order_release);
  }
};

void SurfaceDistance::AccelDeleter::operator()(Accel* a) const {
  delete a;
}

namespace {

/// Top-down median split of the faces by centroid along the widest axis; preorder nodes. `items` (#F face
/// indices) is reordered into leaf order. The centroids travel with their faces (no indirection in the
/// selection), and below the root the two halves are built on two threads (the right half's nodes
/// appended after the left's: the same preorder tree as one thread builds).
void build_tree(std::vector<Node>& nodes, std::vector<int>& items, const std::vector<Vec3>& centroids) {
  struct Item {
    Vec3 c;
    int face = 0;
  };
  std::vector<Item> work(items.size());
  for (size_t i = 0; i < items.size(); ++i) work[i] = {centroids[static_cast<size_t>(items[i])], items[i]};
  struct Builder {
    std::vector<Node>& nodes;
    std::vector<Item>& work;
    bool leaf(int begin, int end, int depth) const { return end - begin <= kLeafSize || depth + 2 >= kMaxDepth; }
    // Splits [begin, end) at its median along the widest axis; returns the middle.
    int split(int begin, int end) {
      Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
      for (int i = begin; i < end; ++i) {
        lo = lo.cwiseMin(work[static_cast<size_t>(i)].c);
        hi = hi.cwiseMax(work[static_cast<size_t>(i)].c);
      }
      int axis = 0;
      (hi - lo).maxCoeff(&axis);
      const int mid = begin + (end - begin) / 2;
      std::nth_element(work.begin() + begin, work.begin() + mid, work.begin() + end,
                       [axis](const Item& a, const Item& b) { return a.c[axis] < b.c[axis]; });
      return mid;
    }
    void build(int begin, int end, int depth) {
      const int id = static_cast<int>(nodes.size());
      nodes.emplace_back();
      if (leaf(begin, end, depth)) {
        nodes[id].first = begin;
        nodes[id].count = end - begin;
        return;
      }
      const int mid = split(begin, end);
      build(begin, mid, depth + 1);
      nodes[id].right = static_cast<int>(nodes.size());
      build(mid, end, depth + 1);
    }
  };
  nodes.clear();
  nodes.reserve(2 * (items.size() / kLeafSize + 1));
  const int n = static_cast<int>(items.size());
  Builder root{nodes, work};
  if (n < 4096 || std::thread::hardware_concurrency() < 2 || root.leaf(0, n, 0)) {
    root.build(0, n, 0);
  } else {
    nodes.emplace_back();
    const int mid = root.split(0, n);
    wide_tree::build_halves_on_two_threads(
        nodes, [&](std::vector<Node>&) { root.build(0, mid, 1); },
        [&](std::vector<Node>& right) {
          Builder{right, work}.build(mid, n, 1);
        });
  }
  for (size_t i = 0; i < items.size(); ++i) items[i] = work[i].face;
}

/// Collapses the binary tree (preorder) into wide nodes: each takes its binary node's grandchildren
/// (a child that is a leaf stays one child). source[4 w + i] = the binary node behind child i of w.
void build_wide(const std::vector<Node>& nodes, std::vector<WideNode>& wide, std::vector<int>& source) {
  wide.clear();
  source.clear();
  if (nodes.empty() || nodes[0].count > 0) return;  // the whole tree is one leaf
  struct Builder {
    const std::vector<Node>& nodes;
    std::vector<WideNode>& wide;
    std::vector<int>& source;
    int make(int b) {
      const int w = static_cast<int>(wide.size());
      wide.emplace_back();
      source.resize(4 * wide.size(), -1);
      int kids[4];
      const int k = wide_tree::wide_children(nodes, b, kids);
      for (int i = 0; i < 4; ++i) {
        WideNode& wn = wide[static_cast<size_t>(w)];
        wn.child[i] = -1;
        wn.first[i] = 0;
        wn.count[i] = 0;
        for (int a = 0; a < 3; ++a) {  // empty: an infinitely far box
          wn.lo[a][i] = wn.hi[a][i] = std::numeric_limits<float>::infinity();
          wn.c[a][i] = wn.n[a][i] = 0.0f;
        }
        wn.tau[i] = wn.rho[i] = 0.0f;
      }
      for (int i = 0; i < k; ++i) {
        source[4 * static_cast<size_t>(w) + i] = kids[i];
        const Node& n = nodes[static_cast<size_t>(kids[i])];
        if (n.count > 0) {
          wide[static_cast<size_t>(w)].first[i] = n.first;
          wide[static_cast<size_t>(w)].count[i] = n.count;
        } else {
          const int cw = make(kids[i]);
          wide[static_cast<size_t>(w)].child[i] = cw;
        }
      }
      return w;
    }
  };
  Builder{nodes, wide, source}.make(0);
}

}  // namespace

SurfaceDistance::SurfaceDistance() : accel_(new Accel) {}
SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(const SurfaceDistance& o)
    : positions_(o.positions_),
      faces_(o.faces_),
      topology_(o.topology_),
      options_(o.options_),
      face_normals_(o.face_normals_),
      generation_(o.generation_),
      changed_at_(o.changed_at_),
      accel_(new Accel(o.accel_ ? *o.accel_ : Accel{})) {}
SurfaceDistance& SurfaceDistance::operator=(const SurfaceDistance& o) {
  if (this != &o) {
    SurfaceDistance copy(o);
    *this = std::move(copy);
  }
  return *this;
}
SurfaceDistance::SurfaceDistance(SurfaceDistance&& o) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&& o) noexcept = default;

SurfaceDistance::SurfaceDistance(const TriMesh& mesh, const SurfaceDistanceOptions& options)
    : SurfaceDistance(mesh.vertices, mesh.faces, MeshTopology(checked_faces(mesh)), options) {}

SurfaceDistance::SurfaceDistance(std::vector<Vec3> positions, std::vector<Triangle> faces, const MeshTopology& topology,
                                 const SurfaceDistanceOptions& options)
    : positions_(std::move(positions)),
      faces_(std::move(faces)),
      topology_(topology),
      options_(options),
      accel_(new Accel) {
  if (faces_.empty()) throw InputError("SurfaceDistance: the mesh has no triangles");
  if (!(options_.long_face_factor > 0.0)) throw InputError("SurfaceDistance: long_face_factor must be > 0");
  const int nv = static_cast<int>(positions_.size());
  if (topology_.num_vertices() != nv)
    throw InputError("SurfaceDistance: the topology has " + std::to_string(topology_.num_vertices()) +
                     " vertices, the mesh " + std::to_string(nv));
  check_faces(faces_, nv);
  check_finite(positions_, "SurfaceDistance");
  changed_at_.assign(positions_.size(), 0);

  Accel& a = *accel_;
  a.index = PointIndex({}, options_.index);
  const size_t nf = faces_.size();
  std::vector<Vec3> centroids(nf);
  for (size_t f = 0; f < nf; ++f)
    centroids[f] = (positions_[faces_[f][0]] + positions_[faces_[f][1]] + positions_[faces_[f][2]]) / 3.0;
  a.slot_face.resize(nf);
  std::iota(a.slot_face.begin(), a.slot_face.end(), 0);
  build_tree(a.nodes, a.slot_face, centroids);
  build_wide(a.nodes, a.wide, a.wide_source);
  for (int i = 0; i < static_cast<int>(a.nodes.size()); ++i)
    (a.nodes[static_cast<size_t>(i)].count > 0 ? a.leaves : a.inner).push_back(i);
  a.face_slot.resize(nf);
  for (size_t s = 0; s < nf; ++s) a.face_slot[static_cast<size_t>(a.slot_face[s])] = static_cast<int>(s);
  for (int v = 0; v < nv; ++v)
    if (topology_.vertex_faces(v).empty()) a.unreferenced.push_back(v);
  a.fbounds.resize(nf + kLeafSize);  // padded: a leaf's bounds are computed kLeafSize at a time
  a.corners.resize(9 * nf);
  face_normals_.resize(nf);
  refit_geometry();
}

void SurfaceDistance::update(std::vector<Vec3> positions) {
  if (positions.size() != positions_.size())
    throw InputError("SurfaceDistance::update: " + std::to_string(positions.size()) + " positions for a mesh of " +
                     std::to_string(positions_.size()) + " vertices");
  check_finite(positions, "SurfaceDistance::update");
  mark_moved(positions);
  positions_ = std::move(positions);
  refit_geometry(true);
}

void SurfaceDistance::refit(std::span<const Vec3> positions) {
  if (positions.size() != positions_.size())
    throw InputError("SurfaceDistance::refit: " + std::to_string(positions.size()) + " positions for a mesh of " +
                     std::to_string(positions_.size()) + " vertices");
  check_finite(positions, "SurfaceDistance::refit");
  mark_moved(positions);
  std::copy(positions.begin(), positions.end(), positions_.begin());
  refit_geometry(true);
}

namespace {

/// Per node of the binary tree (preorder): 1 when a slot below it is flagged in `slots` (#F), bottom-up.
std::vector<char> nodes_holding(const std::vector<Node>& nodes, const std::vector<char>& slots) {
  std::vector<char> flag(nodes.size(), 0);
  for (size_t i = nodes.size(); i-- > 0;) {
    const Node& nd = nodes[i];
    flag[i] = nd.count > 0
                  ? static_cast<char>(std::any_of(slots.begin() + nd.first, slots.begin() + nd.first + nd.count,
                                                  [](char m) { return m != 0; }))
                  : static_cast<char>(flag[i + 1] | flag[static_cast<size_t>(nd.right)]);
  }
  return flag;
}

}  // namespace

void SurfaceDistance::mark_moved(std::span<const Vec3> next) {
  ++generation_;
  // Bitwise: a position that is the same number gives the same answers.
  for (size_t v = 0; v < next.size(); ++v)
    // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison)
    if (std::memcmp(next[v].data(), positions_[v].data(), sizeof(double) * 3) != 0) changed_at_[v] = generation_;
}

void SurfaceDistance::refit_geometry(bool only_moved) {
  Accel& a = *accel_;
  a.invalidate();
  const int nf = static_cast<int>(faces_.size());
  // Only what the last move changed (the triangles with a corner stamped now, the nodes above them),
  // when that is at most a quarter of the triangles: everything else keeps the values a full refit
  // would compute again from the same corners.
  std::vector<int> moved_slots;
  if (only_moved) {
    for (int s = 0; s < nf && only_moved; ++s) {
      const Triangle& t = faces_[static_cast<size_t>(a.slot_face[static_cast<size_t>(s)])];
      if (changed_at_[t[0]] == generation_ || changed_at_[t[1]] == generation_ || changed_at_[t[2]] == generation_)
        moved_slots.push_back(s);
      if (moved_slots.size() > static_cast<size_t>(nf) / 4) only_moved = false;
    }
  }
  // Per triangle (slot, leaf order): its corners, unit normal and the float cylinder around its plane, for
  // slots[0, count), four at a time (triangle_cylinders4; a last group of fewer repeats its first slot).
  auto refit_slots = [&](const int* slots, int count) {
    for (int k = 0; k < count; k += 4) {
      const int lanes = std::min(4, count - k);
      const Vec3* corners[4][3];
      for (int l = 0; l < 4; ++l) {
        const size_t s = static_cast<size_t>(slots[k + (l < lanes ? l : 0)]);
        const Triangle& t = faces_[static_cast<size_t>(a.slot_face[s])];
        for (int j = 0; j < 3; ++j) corners[l][j] = &positions_[t[j]];
      }
      const TriangleCylinders4 r = triangle_cylinders4(corners);
      for (int l = 0; l < lanes; ++l) {
        const size_t s = static_cast<size_t>(slots[k + l]);
        double* c = &a.corners[9 * s];
        for (int j = 0; j < 3; ++j)
          for (int x = 0; x < 3; ++x) c[3 * j + x] = (*corners[l][j])[x];
        face_normals_[static_cast<size_t>(a.slot_face[s])] = Vec3(r.normal[0][l], r.normal[1][l], r.normal[2][l]);
        for (int x = 0; x < 3; ++x) {
          a.fbounds.c[x][s] = r.c[x][l];
          a.fbounds.n[x][s] = r.n[x][l];
        }
        a.fbounds.tau[s] = r.tau[l];
        a.fbounds.rho[s] = r.rho[l];
      }
    }
  };
  // Boxes and cylinders bottom-up (children follow their parent in preorder). A leaf's cylinder is fitted
  // to its corners (axis = its area-weighted normal); an internal node's holds its children's cylinders:
  // a point c_i + a n_i + b u (|a| <= tau_i, b <= rho_i, u a unit vector normal to n_i) of child i has
  // |(x - c) . n| <= |(c_i - c) . n| + tau_i |cos t| + rho_i sin t and a lateral distance
  // <= |lateral(c_i - c)| + tau_i sin t + rho_i, t the angle between n_i and n.
  a.node_area.resize(a.nodes.size());
  ChunkOptions leaf_chunks;  // a leaf holds up to kLeafSize triangles
  leaf_chunks.chunk = 16;
  leaf_chunks.min_per_thread = 64;
  std::vector<char> node_moved;  // only_moved: the nodes to refit (a moved triangle below them)
  if (only_moved) {
    std::vector<char> slot_moved(static_cast<size_t>(nf), 0);
    for (int s : moved_slots) slot_moved[static_cast<size_t>(s)] = 1;
    node_moved = nodes_holding(a.nodes, slot_moved);
  }
  // A leaf's box, area-weighted normal and cylinder, from its triangles' corners.
  auto refit_leaf = [&](int i) {
    Node& n = a.nodes[static_cast<size_t>(i)];
    Vec3 area = Vec3::Zero(), centre = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      n.lo[k] = kInf;
      n.hi[k] = -kInf;
    }
    for (int s = n.first; s < n.first + n.count; ++s) {
      const double* c = &a.corners[9 * static_cast<size_t>(s)];
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) {
          n.lo[k] = std::min(n.lo[k], c[3 * j + k]);
          n.hi[k] = std::max(n.hi[k], c[3 * j + k]);
        }
      const Vec3 x0(c[0], c[1], c[2]), x1(c[3], c[4], c[5]), x2(c[6], c[7], c[8]);
      area += (x1 - x0).cross(x2 - x0);
    }
    for (int k = 0; k < 3; ++k) centre[k] = 0.5 * (n.lo[k] + n.hi[k]);
    const double len = area.norm();
    const Vec3 axis = len > 0.0 ? Vec3(area / len) : Vec3::UnitX();
    wide_tree::CylinderFit fit(centre, axis);
    for (int s = n.first; s < n.first + n.count; ++s) {
      const double* c = &a.corners[9 * static_cast<size_t>(s)];
      for (size_t j = 0; j < 3; ++j) fit.add(Vec3(c[3 * j], c[3 * j + 1], c[3 * j + 2]));
    }
    fit.store(n);
    a.node_area[static_cast<size_t>(i)] = area;
  };
  // Independent per triangle and per leaf: on both cores for a large mesh. A full refit takes a leaf's
  // triangles and then the leaf while its corners are in cache. Then the internal nodes, from the last
  // to the first (children follow their parent in preorder).
  if (only_moved) {
    parallel_chunks(static_cast<int>(moved_slots.size()),
                    [&](int begin, int end) { refit_slots(moved_slots.data() + begin, end - begin); });
  }
  parallel_chunks(
      static_cast<int>(a.leaves.size()),
      [&](int begin, int end) {
        for (int leaf = begin; leaf < end; ++leaf) {
          const int i = a.leaves[static_cast<size_t>(leaf)];
          if (only_moved && !node_moved[static_cast<size_t>(i)]) continue;
          if (!only_moved) {
            const Node& n = a.nodes[static_cast<size_t>(i)];
            int slots[kLeafSize];
            for (int first = n.first; first < n.first + n.count; first += kLeafSize) {
              const int count = std::min(kLeafSize, n.first + n.count - first);
              std::iota(slots, slots + count, first);
              refit_slots(slots, count);
            }
          }
          refit_leaf(i);
        }
      },
      leaf_chunks);
  for (auto it = a.inner.rbegin(); it != a.inner.rend(); ++it) {
    const int i = *it;
    if (only_moved && !node_moved[static_cast<size_t>(i)]) continue;
    Node& n = a.nodes[static_cast<size_t>(i)];
    Vec3 centre = Vec3::Zero();
    const size_t li = static_cast<size_t>(i) + 1, ri = static_cast<size_t>(n.right);
    const Node& l = a.nodes[li];
    const Node& r = a.nodes[ri];
    for (int k = 0; k < 3; ++k) {
      n.lo[k] = std::min(l.lo[k], r.lo[k]);
      n.hi[k] = std::max(l.hi[k], r.hi[k]);
      centre[k] = 0.5 * (n.lo[k] + n.hi[k]);
    }
    const Vec3 area = a.node_area[li] + a.node_area[ri];
    const double len = area.norm();
    const Vec3 axis = len > 0.0 ? Vec3(area / len) : Vec3::UnitX();
    double tau = 0.0, rho = 0.0;
    for (const Node* ch : {&l, &r}) {
      const Vec3 d = Vec3(ch->c[0], ch->c[1], ch->c[2]) - centre;
      const double cos_t = std::min(1.0, std::abs(axis.dot(Vec3(ch->n[0], ch->n[1], ch->n[2]))));
      const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t)) + 1e-12;
      const double z = d.dot(axis);
      tau = std::max(tau, std::abs(z) + ch->tau * cos_t + ch->rho * sin_t);
      rho = std::max(rho, std::sqrt(std::max(0.0, d.squaredNorm() - z * z)) + ch->tau * sin_t + ch->rho);
    }
    const double pad = 1e-12 * (1.0 + centre.cwiseAbs().maxCoeff());
    for (int k = 0; k < 3; ++k) {
      n.c[k] = centre[k];
      n.n[k] = axis[k];
    }
    n.tau = tau * (1.0 + 1e-9) + pad;
    n.rho = rho * (1.0 + 1e-9) + pad;
    a.node_area[static_cast<size_t>(i)] = area;
  }
  // The wide nodes' float copies of their children's bounds.
  for (size_t w = 0; w < a.wide.size(); ++w) {
    WideNode& wn = a.wide[w];
    for (int i = 0; i < 4; ++i) {
      const int b = a.wide_source[4 * w + static_cast<size_t>(i)];
      if (b < 0 || (only_moved && !node_moved[static_cast<size_t>(b)])) continue;
      const Node& n = a.nodes[static_cast<size_t>(b)];
      float fc[3], fn[3];
      float_cylinder(n.c, n.n, n.tau, n.rho, fc, fn, wn.tau[i], wn.rho[i]);
      for (int k = 0; k < 3; ++k) {
        wn.lo[k][i] = round_down(n.lo[k]);
        wn.hi[k][i] = round_up(n.hi[k]);
        wn.c[k][i] = fc[k];
        wn.n[k][i] = fn[k];
      }
    }
  }
  a.magnitude = 0.0;
  if (!a.nodes.empty())
    for (int k = 0; k < 3; ++k)
      a.magnitude = std::max({a.magnitude, std::abs(a.nodes[0].lo[k]), std::abs(a.nodes[0].hi[k])});
}

Vec3 SurfaceDistance::vertex_pseudonormal(int v) const {
  Vec3 sum = Vec3::Zero();
  for (int f : topology_.vertex_faces(v)) {
    const Triangle& t = faces_[static_cast<size_t>(f)];
    for (int k = 0; k < 3; ++k) {
      if (t[k] != v) continue;
      const Vec3 e1 = positions_[t[(k + 1) % 3]] - positions_[t[k]], e2 = positions_[t[(k + 2) % 3]] - positions_[t[k]];
      sum += std::atan2(e1.cross(e2).norm(), e1.dot(e2)) * face_normals_[static_cast<size_t>(f)];
    }
  }
  const double len = sum.norm();
  return len > 0.0 ? Vec3(sum / len) : Vec3::Zero();
}

const std::vector<Vec3>& SurfaceDistance::vertex_normals() const {
  static const std::vector<Vec3> kNone;
  if (!accel_) return kNone;
  Accel& a = *accel_;
  if (!a.normals_ready.load(std::memory_order_acquire)) {
    const std::lock_guard<std::mutex> lock(a.mutex);
    if (!a.normals_ready.load(std::memory_order_relaxed)) {
      a.vertex_normals.resize(positions_.size());
      for (size_t v = 0; v < positions_.size(); ++v) a.vertex_normals[v] = vertex_pseudonormal(static_cast<int>(v));
      a.normals_ready.store(true, std::memory_order_release);
    }
  }
  return a.vertex_normals;
}

const PointIndex& SurfaceDistance::vertex_index() const {
  static const PointIndex kNone;
  if (!accel_) return kNone;
  Accel& a = *accel_;
  if (!a.index_ready.load(std::memory_order_acquire)) {
    const std::lock_guard<std::mutex> lock(a.mutex);
    if (!a.index_ready.load(std::memory_order_relaxed)) {
      a.index = PointIndex(positions_, options_.index);
      a.index_ready.store(true, std::memory_order_release);
    }
  }
  return a.index;
}

namespace {

struct EdgeStats {
  double longest_edge = 0.0, allowance = 0.0;
  std::vector<int> long_faces;
};

EdgeStats edge_stats(const std::vector<Vec3>& x, const std::vector<Triangle>& faces, double long_face_factor) {
  EdgeStats st;
  const size_t nf = faces.size();
  std::vector<double> longest(nf, 0.0);
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = faces[f];
    for (int k = 0; k < 3; ++k) longest[f] = std::max(longest[f], (x[t[(k + 1) % 3]] - x[t[k]]).norm());
    st.longest_edge = std::max(st.longest_edge, longest[f]);
  }
  std::vector<double> sorted = longest;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(nf / 2), sorted.end());
  const double cut = long_face_factor * sorted[nf / 2];
  for (size_t f = 0; f < nf; ++f) {
    if (longest[f] > cut) {
      st.long_faces.push_back(static_cast<int>(f));
      continue;
    }
    const Triangle& t = faces[f];
    st.allowance = std::max(st.allowance, triangle_covering_radius(x[t[0]], x[t[1]], x[t[2]]));
  }
  return st;
}

}  // namespace

#define CROWNLINK_LAZY_STATS()                                                                                 \
  Accel& a = *accel_;                                                                                          \
  if (!a.stats_ready.load(std::memory_order_acquire)) {                                                        \
    const std::lock_guard<std::mutex> lock(a.mutex);                                                           \
    if (!a.stats_ready.load(std::memory_order_relaxed)) {                                                      \
      EdgeStats st = faces_.empty() ? EdgeStats{} : edge_stats(positions_, faces_, options_.long_face_factor); \
      a.longest_edge = st.longest_edge;                                                                        \
      a.allowance = st.allowance;                                                                              \
      a.long_faces = std::move(st.long_faces);                                                                 \
      a.stats_ready.store(true, std::memory_order_release);                                                    \
    }                                                                                                          \
  }

double SurfaceDistance::longest_edge() const {
  if (!accel_) return 0.0;
  CROWNLINK_LAZY_STATS();
  return a.longest_edge;
}

double SurfaceDistance::search_allowance() const {
  if (!accel_) return 0.0;
  CROWNLINK_LAZY_STATS();
  return a.allowance;
}

const std::vector<int>& SurfaceDistance::long_faces() const {
  static const std::vector<int> kNone;
  if (!accel_) return kNone;
  CROWNLINK_LAZY_STATS();
  return a.long_faces;
}

#undef CROWNLINK_LAZY_STATS

bool SurfaceDistance::outside_of_vertex(const Vec3& p, int v) const {
  if (v < 0 || v >= num_vertices()) throw InputError("SurfaceDistance: vertex " + std::to_string(v) + " out of range");
  return (p - positions_[v]).dot(vertex_pseudonormal(v)) >= 0.0;
}

Vec3 SurfaceDistance::pseudonormal(int face, const Vec3& bary) const {
  const Triangle& t = faces_[face];
  int zeros = 0, zero_slot = -1, live_slot = -1;
  for (int k = 0; k < 3; ++k) {
    if (bary[k] == 0.0) {
      ++zeros;
      zero_slot = k;
    } else {
      live_slot = k;
    }
  }
  Vec3 n = face_normals_[face];
  if (zeros == 2) {  // a corner
    n = vertex_pseudonormal(t[live_slot]);
  } else if (zeros == 1) {  // an edge: the faces holding both of its vertices
    const int a = t[(zero_slot + 1) % 3], b = t[(zero_slot + 2) % 3];
    Vec3 sum = Vec3::Zero();
    for (int f : topology_.vertex_faces(a)) {
      const Triangle& g = faces_[f];
      if (g[0] == b || g[1] == b || g[2] == b) sum += face_normals_[f];
    }
    n = sum;
  }
  if (n.squaredNorm() == 0.0) n = face_normals_[face];
  return n;
}

bool SurfaceDistance::outside_at(const Vec3& p, const Vec3& point, int face, const Vec3& barycentric) const {
  const Vec3 d = p - point;
  const Triangle& t = faces_[face];
  int zeros = 0, live_slot = -1;
  for (int k = 0; k < 3; ++k) {
    if (barycentric[k] == 0.0)
      ++zeros;
    else
      live_slot = k;
  }
  if (zeros == 2) {
    // At a corner, the angle-weighted normal's side without its angles (an arctangent per face): when
    // d lies clearly on the same side of every face around the corner (unit normals, by more than 1e-9
    // |d|, far above the rounding of the weighted sum, of its normalization and of the dot products), the
    // weighted sum's dot product has that sign too. Otherwise (a saddle corner, d nearly in a face's
    // plane) the pseudonormal decides, as everywhere else.
    const double margin = 1e-9 * d.norm();
    int above = 0, below = 0, around = 0;
    for (int f : topology_.vertex_faces(t[live_slot])) {
      const double s = d.dot(face_normals_[static_cast<size_t>(f)]);
      above += s > margin;
      below += s < -margin;
      ++around;
    }
    if (around > 0 && above == around) return true;
    if (around > 0 && below == around) return false;
  }
  return d.dot(pseudonormal(face, barycentric)) >= 0.0;
}

SurfaceDistance::Hit SurfaceDistance::closest(const Vec3& p) const {
  if (empty()) throw InputError("SurfaceDistance::closest on an empty surface");
  Hit hit;
  solve(p, -1, -1, true, hit);
  return hit;
}

namespace {
void check_hint(const SurfaceDistance& d, int hint_vertex, const char* what) {
  if (d.empty()) throw InputError(std::string("SurfaceDistance::") + what + " on an empty surface");
  if (hint_vertex < 0 || hint_vertex >= d.num_vertices())
    throw InputError("SurfaceDistance: hint vertex " + std::to_string(hint_vertex) + " out of range [0, " +
                     std::to_string(d.num_vertices()) + ")");
}
}  // namespace

SurfaceDistance::Hit SurfaceDistance::closest_from_hint(const Vec3& p, int hint_vertex) const {
  check_hint(*this, hint_vertex, "closest_from_hint");
  Hit hit;
  solve(p, hint_vertex, -1, true, hit);
  return hit;
}

double SurfaceDistance::signed_distance_from_hint(const Vec3& p, int hint_vertex) const {
  check_hint(*this, hint_vertex, "signed_distance_from_hint");
  Hit hit;
  solve(p, hint_vertex, -1, false, hit);
  return hit.signed_distance();
}

Neighbor SurfaceDistance::nearest_vertex(const Vec3& p) const {
  if (empty()) return vertex_index().nearest(p);  // vertices without faces: the kd-tree
  Hit hit;
  solve(p, -1, -1, true, hit);
  return {hit.nearest_vertex, hit.nearest_vertex_distance};
}

void SurfaceDistance::closest_all(std::span<const Vec3> points, std::span<const int> hints,
                                  std::vector<SurfaceHit>& out) const {
  ClosestQuery q;
  q.hint_vertices = hints;
  closest_all(points, out, q);
}

namespace {

/// Throws InputError (naming the query `caller`) unless `hints` is empty or #points entries in [-1, limit).
void check_hint_span(std::span<const int> hints, size_t n, int limit, const char* what, const char* caller) {
  if (hints.empty()) return;
  if (hints.size() != n)
    throw InputError(std::string(caller) + ": " + std::to_string(hints.size()) + " " + what + " for " +
                     std::to_string(n) + " points");
  for (int h : hints)
    if (h < -1 || h >= limit)
      throw InputError(std::string(caller) + ": " + what + " " + std::to_string(h) + " out of range [-1, " +
                       std::to_string(limit) + ")");
}

/// The points in the tree's leaf order of their seed faces (a counting sort; `seed(i)` = a face or -1):
/// consecutive queries then walk the same nodes and triangles, which stay in cache (about half the cost
/// of a query is cache misses otherwise).
template <class Seed>
std::vector<int> leaf_order(size_t n, const std::vector<int>& face_slot, const Seed& seed) {
  const size_t nf = face_slot.size();
  std::vector<int> order(n), start(nf + 1, 0), key(n);
  for (size_t i = 0; i < n; ++i) {
    const int f = seed(i);
    key[i] = f >= 0 ? face_slot[static_cast<size_t>(f)] : 0;
    ++start[static_cast<size_t>(key[i]) + 1];
  }
  for (size_t s = 0; s < nf; ++s) start[s + 1] += start[s];
  for (size_t i = 0; i < n; ++i) order[static_cast<size_t>(start[static_cast<size_t>(key[i])]++)] = static_cast<int>(i);
  return order;
}

/// body(i) for every point i, in `order`, in chunks on up to max_threads threads (0 = all).
template <class Body>
void for_each_in_order(const std::vector<int>& order, int max_threads, const Body& body) {
  ChunkOptions chunks;
  chunks.max_threads = max_threads;
  parallel_chunks(
      static_cast<int>(order.size()),
      [&](int begin, int end) {
        for (int k = begin; k < end; ++k) body(static_cast<size_t>(order[static_cast<size_t>(k)]));
      },
      chunks);
}

}  // namespace

void SurfaceDistance::closest_all(std::span<const Vec3> points, std::vector<SurfaceHit>& out,
                                  const ClosestQuery& query) const {
  if (empty()) throw InputError("SurfaceDistance::closest_all on an empty surface");
  const size_t n = points.size();
  check_hint_span(query.hint_vertices, n, num_vertices(), "hint vertices", "SurfaceDistance::closest_all");
  check_hint_span(query.hint_faces, n, static_cast<int>(faces_.size()), "hint faces", "SurfaceDistance::closest_all");
  check_finite(points, "SurfaceDistance::closest_all");
  out.resize(n);
  auto hint_vertex = [&](size_t i) { return query.hint_vertices.empty() ? -1 : query.hint_vertices[i]; };
  auto hint_face = [&](size_t i) { return query.hint_faces.empty() ? -1 : query.hint_faces[i]; };
  const std::vector<int> order = leaf_order(n, accel_->face_slot, [&](size_t i) {
    const int f = hint_face(i), v = hint_vertex(i);
    if (f < 0 && v >= 0 && !topology_.vertex_faces(v).empty()) return topology_.vertex_faces(v)[0];
    return f;
  });
  for_each_in_order(order, query.max_threads,
                    [&](size_t i) { solve(points[i], hint_vertex(i), hint_face(i), query.nearest_vertex, out[i]); });
}

/// What moved since a generation: per triangle slot, and per wide node a bit per child whose subtree
/// holds a moved triangle.
struct SurfaceDistance::MovedSince {
  std::vector<char> slot;
  std::vector<unsigned char> wide_children;
};

void SurfaceDistance::closest_all_since(std::span<const Vec3> points, std::vector<SurfaceHit>& out, std::uint64_t since,
                                        const ClosestQuery& query, std::span<const char> redo) const {
  if (empty()) throw InputError("SurfaceDistance::closest_all_since on an empty surface");
  const size_t n = points.size();
  if (out.size() != n)
    throw InputError("SurfaceDistance::closest_all_since: " + std::to_string(out.size()) + " earlier answers for " +
                     std::to_string(n) + " points");
  if (!redo.empty() && redo.size() != n)
    throw InputError("SurfaceDistance::closest_all_since: " + std::to_string(redo.size()) + " redo flags for " +
                     std::to_string(n) + " points");
  if (since > generation_)
    throw InputError("SurfaceDistance::closest_all_since: generation " + std::to_string(since) +
                     " is later than the surface's " + std::to_string(generation_));
  check_hint_span(query.hint_vertices, n, num_vertices(), "hint vertices", "SurfaceDistance::closest_all_since");
  check_finite(points, "SurfaceDistance::closest_all_since");
  const int nf = static_cast<int>(faces_.size());
  for (size_t i = 0; i < n; ++i)
    if (out[i].face < -1 || out[i].face >= nf)
      throw InputError("SurfaceDistance::closest_all_since: earlier answer " + std::to_string(i) + " has face " +
                       std::to_string(out[i].face) + " out of range [-1, " + std::to_string(nf) + ")");

  const Accel& a = *accel_;
  MovedSince moved;
  moved.slot.assign(static_cast<size_t>(nf), 0);
  bool any = false;
  for (int s = 0; s < nf; ++s) {
    const Triangle& t = faces_[static_cast<size_t>(a.slot_face[static_cast<size_t>(s)])];
    if (changed_at_[t[0]] > since || changed_at_[t[1]] > since || changed_at_[t[2]] > since) {
      moved.slot[static_cast<size_t>(s)] = 1;
      any = true;
    }
  }
  const bool any_redo = std::any_of(redo.begin(), redo.end(), [](char r) { return r != 0; }) ||
                        std::any_of(out.begin(), out.end(), [](const SurfaceHit& h) { return h.face < 0; });
  if (!any && !any_redo) return;  // nothing moved: every answer stands
  // The nodes holding a moved triangle, then the wide nodes' bits.
  const std::vector<char> node_moved = nodes_holding(a.nodes, moved.slot);
  moved.wide_children.assign(a.wide.size(), 0);
  for (size_t w = 0; w < a.wide.size(); ++w)
    for (int c = 0; c < 4; ++c) {
      const int b = a.wide_source[4 * w + static_cast<size_t>(c)];
      if (b >= 0 && node_moved[static_cast<size_t>(b)]) moved.wide_children[w] |= static_cast<unsigned char>(1u << c);
    }

  auto hint_vertex = [&](size_t i) { return query.hint_vertices.empty() ? -1 : query.hint_vertices[i]; };
  const std::vector<int> order = leaf_order(n, a.face_slot, [&](size_t i) { return out[i].face; });
  for_each_in_order(order, query.max_threads, [&](size_t i) {
    SurfaceHit& h = out[i];
    const int nearest = h.nearest_vertex;
    const bool again = (!redo.empty() && redo[i]) || h.face < 0 ||
                       moved.slot[static_cast<size_t>(a.face_slot[static_cast<size_t>(h.face)])] ||
                       (query.nearest_vertex && (nearest < 0 || changed_at_[static_cast<size_t>(nearest)] > since));
    if (again)
      solve(points[i], hint_vertex(i), h.face, query.nearest_vertex, h);
    else
      solve(points[i], -1, h.face, query.nearest_vertex, h, &moved);  // the old face re-tested exactly
  });
}

void SurfaceDistance::solve(const Vec3& p, int hint_vertex, int hint_face, bool want_nearest, Hit& hit,
                            const MovedSince* moved) const {
  const Accel& a = *accel_;
  const int old_vertex = moved ? hit.nearest_vertex : -1;  // an earlier answer's (unmoved) nearest vertex
  double best2 = kInf;
  int best_face = -1;
  TrianglePoint best_point;
  double vertex2 = kInf;  // nearest vertex so far (want_nearest)
  int vertex = -1;

  auto offer_vertex = [&](int v, const Vec3& x) {
    const double d2 = (p - x).squaredNorm();
    if (d2 < vertex2 || (d2 == vertex2 && v < vertex)) {
      vertex2 = d2;
      vertex = v;
    }
  };
  // Exact test of the triangle in slot s (ties go to the lower face index: the answer does not depend on
  // the hints or the visiting order).
  auto test_slot = [&](int s) {
    const double* c = &a.corners[9 * static_cast<size_t>(s)];
    const Vec3 x0(c[0], c[1], c[2]), x1(c[3], c[4], c[5]), x2(c[6], c[7], c[8]);
    const int f = a.slot_face[static_cast<size_t>(s)];
    if (want_nearest) {
      const Triangle& t = faces_[static_cast<size_t>(f)];
      offer_vertex(t[0], x0);
      offer_vertex(t[1], x1);
      offer_vertex(t[2], x2);
    }
    const TrianglePoint r = closest_point_on_triangle(p, x0, x1, x2);
    if (r.squared_distance < best2 || (r.squared_distance == best2 && f < best_face)) {
      best2 = r.squared_distance;
      best_face = f;
      best_point = r;
    }
  };

  // 1. Seeds: an achieved distance from the hints, so that the traversal prunes from the start. The hint
  // face (a warm start: usually the answer or next to it) alone when given, else the hint vertex's faces.
  // The seeds' slots (up to kMaxSeeds): testing one again in its leaf cannot change the answer (the same
  // distance and face), so the leaves skip them.
  constexpr int kMaxSeeds = 16;
  int seeds[kMaxSeeds];
  int num_seeds = 0;
  auto seed_slot = [&](int s) {
    test_slot(s);
    if (num_seeds < kMaxSeeds) seeds[num_seeds++] = s;
  };
  if (hint_face >= 0) seed_slot(a.face_slot[static_cast<size_t>(hint_face)]);
  if (want_nearest && hint_vertex >= 0) offer_vertex(hint_vertex, positions_[static_cast<size_t>(hint_vertex)]);
  // Since an earlier answer (`moved`): its face and vertex, which did not move, are still the nearest of
  // everything that did not move; only what moved is searched below.
  if (want_nearest && old_vertex >= 0) offer_vertex(old_vertex, positions_[static_cast<size_t>(old_vertex)]);
  if (hint_vertex >= 0 && hint_face < 0) {
    for (int f : topology_.vertex_faces(hint_vertex)) seed_slot(a.face_slot[static_cast<size_t>(f)]);
  }

  // 2. The hierarchy, nearest child first, on the wide float nodes. A child is skipped when its bound
  // lies farther than the best face (and, for the nearest vertex, the best vertex: every vertex of a
  // subtree is inside its box and its cylinder); a triangle when its cylinder does. Every skip is by a
  // lower bound (less the float allowance) > an achieved distance >= the true one, so the closest
  // triangle (and vertex) is never skipped.
  const float px = static_cast<float>(p.x()), py = static_cast<float>(p.y()), pz = static_cast<float>(p.z());
  const double allowance = kFloatMargin * (1.0 + a.magnitude + p.cwiseAbs().maxCoeff());
  // Squared thresholds in float: a bound (float) may be kept when <= them.
  auto threshold2 = [&](double d2) {
    if (!(d2 < kInf)) return std::numeric_limits<float>::infinity();
    const double t = std::sqrt(d2) * (1.0 + kSlack) + allowance;
    return round_up(t * t);
  };
  float node_limit = threshold2(want_nearest ? std::max(best2, vertex2) : best2);
  float face_limit = threshold2(best2);
  auto offer_face = [&](int s) {
    const double before = best2, before_vertex = vertex2;
    test_slot(s);
    if (best2 != before || vertex2 != before_vertex) {
      node_limit = threshold2(want_nearest ? std::max(best2, vertex2) : best2);
      face_limit = threshold2(best2);
    }
  };
  // offer_face() of `n` (1 to 4) slots at once, in their order; only without the nearest vertex.
  auto offer_faces = [&](const int* slots, int n) {
    assert(!want_nearest && n >= 1 && n <= 4);
    const double* corners[4] = {};
    // Lane 0 is filled whatever n (the static analyzer cannot see that n >= 1).
    for (int k = 0; k < std::max(n, 1); ++k) corners[k] = &a.corners[9 * static_cast<size_t>(slots[k])];
    TrianglePoint r[4];
    closest_points_on_triangles(p, corners, n, r);
    const double before = best2;
    for (int k = 0; k < n; ++k) {
      const int f = a.slot_face[static_cast<size_t>(slots[k])];
      if (r[k].squared_distance < best2 || (r[k].squared_distance == best2 && f < best_face)) {
        best2 = r[k].squared_distance;
        best_face = f;
        best_point = r[k];
      }
    }
    if (best2 != before) node_limit = face_limit = threshold2(best2);
  };
  int pending[4];  // slots kept for offer_faces(), tested when there are four and after the traversal
  int num_pending = 0;
  const FloatTriBounds& tb = a.fbounds;
  auto visit_chunk = [&](int first, int count) {
    // All kLeafSize slots, whatever `count` (the arrays are padded): a fixed trip count vectorizes.
    float bound[kLeafSize];
    for (int j = 0; j < kLeafSize; ++j) {
      const size_t s = static_cast<size_t>(first) + static_cast<size_t>(j);
      const float ex = px - tb.c[0][s], ey = py - tb.c[1][s], ez = pz - tb.c[2][s];
      const float z = ex * tb.n[0][s] + ey * tb.n[1][s] + ez * tb.n[2][s];
      const float dz = std::max(std::abs(z) - tb.tau[s], 0.0f);
      const float lx = ex - z * tb.n[0][s], ly = ey - z * tb.n[1][s], lz = ez - z * tb.n[2][s];
      const float dr = std::max(std::sqrt(lx * lx + ly * ly + lz * lz) - tb.rho[s], 0.0f);
      bound[j] = dz * dz + dr * dr;
    }
    static_assert(kLeafSize <= 32, "a leaf's slots are the bits of one 32-bit word");
    std::uint32_t seeded = 0;  // this chunk's seed slots: tested (and their corners offered) already
    for (int k = 0; k < num_seeds; ++k)
      if (const unsigned j = static_cast<unsigned>(seeds[k] - first); j < 32u) seeded |= std::uint32_t{1} << j;
    if (!want_nearest) {
      // The slots the limit keeps, as bits (one vectorized compare), join the pending ones; every four are
      // tested at once (closest_points_on_triangles: the same values as one by one), across leaves, and
      // the limit tightens after each four. A slot tested so that the one-by-one order would have skipped
      // lies beyond a limit above the best distance, so it cannot win or tie: the same answer.
      std::uint32_t kept = 0;
      for (int j = 0; j < kLeafSize; ++j) kept |= static_cast<std::uint32_t>(!(bound[j] > face_limit)) << j;
      if (count < 32) kept &= (std::uint32_t{1} << count) - 1;
      kept &= ~seeded;
      if (moved) {  // since an earlier answer: only the triangles that moved can be nearer
        std::uint32_t moved_slots = 0;
        for (int j = 0; j < count; ++j)
          moved_slots |=
              static_cast<std::uint32_t>(moved->slot[static_cast<size_t>(first) + static_cast<size_t>(j)] != 0) << j;
        kept &= moved_slots;
      }
      for (; kept != 0; kept &= kept - 1) {
        const int j = std::countr_zero(kept);
        if (bound[j] > face_limit) continue;
        pending[num_pending++] = first + j;
        if (num_pending == 4) {
          offer_faces(pending, 4);
          num_pending = 0;
        }
      }
      return;
    }
    // With the nearest vertex: every slot's corners are offered, then its triangle within the limit.
    for (int j = 0; j < count; ++j) {
      const int s = first + j;
      if ((seeded >> j) & 1u) continue;
      if (moved && !moved->slot[static_cast<size_t>(s)]) continue;  // not nearer than the earlier answer
      const double* c = &a.corners[9 * static_cast<size_t>(s)];
      const Triangle& t = faces_[static_cast<size_t>(a.slot_face[static_cast<size_t>(s)])];
      const double before = vertex2;
      offer_vertex(t[0], Vec3(c[0], c[1], c[2]));
      offer_vertex(t[1], Vec3(c[3], c[4], c[5]));
      offer_vertex(t[2], Vec3(c[6], c[7], c[8]));
      if (vertex2 != before) node_limit = threshold2(std::max(best2, vertex2));
      if (bound[j] > face_limit) continue;
      offer_face(s);
    }
  };
  auto visit_leaf = [&](int first, int count) {
    // In chunks of a leaf's size (only a tree that hit its depth limit has longer leaves).
    for (; count > kLeafSize; first += kLeafSize, count -= kLeafSize) visit_chunk(first, kLeafSize);
    visit_chunk(first, count);
  };
  if (a.wide.empty() || !(allowance < 1e20)) {
    // The tree is one leaf, or coordinates beyond 1e25 mm, where floats cannot bound: every triangle.
    for (int s = 0; s < static_cast<int>(faces_.size()); ++s) {
      if (moved && !moved->slot[static_cast<size_t>(s)]) continue;
      if (want_nearest) {
        const Triangle& t = faces_[static_cast<size_t>(a.slot_face[static_cast<size_t>(s)])];
        for (int k = 0; k < 3; ++k) offer_vertex(t[k], positions_[static_cast<size_t>(t[k])]);
      }
      test_slot(s);
    }
  } else {
    struct Entry {
      int id;     // a wide node (count 0) or the first slot of a leaf
      int count;  // triangles of a leaf; 0 for a wide node
      float d2;
    };
    wide_tree::QueryStack<4 * kMaxDepth + 8> stack;
    stack.push(0, 0, 0.0f);
    const bool warm = hint_face >= 0;  // started from a face near the answer (or the answer itself)
    while (stack.top > 0) {
      const int top = --stack.top;
      const float d2 = stack.d2[top];
      if (d2 > node_limit) continue;
      const int id = stack.id[top], count = stack.count[top];
      if (count > 0) {
        visit_leaf(id, count);
        continue;
      }
      const WideNode& w = a.wide[static_cast<size_t>(id)];
      float bound[4];
      for (int i = 0; i < 4; ++i) {  // four children at once (the loop vectorizes)
        bound[i] = wide_tree::box_cylinder_bound2(w, i, px, py, pz);
      }
      const unsigned moved_children = moved ? moved->wide_children[static_cast<size_t>(id)] : 0xFu;
      if (warm) {
        // From a warm start the search mostly proves the face it has, in any order: every child pushed
        // unsorted with its bound, which the pop tests. Keeping only those within the limit would make the
        // stack's top, and so the next pop, wait for the bounds (square roots); this way the next node's
        // loads start at once.
        for (int i = 0; i < 4; ++i) {
          const bool keep = static_cast<bool>((moved_children >> i) & 1u) &
                            ((w.child[i] >= 0) | (w.count[i] > 0));  // not an empty slot
          stack.push_if(keep, w.child[i] >= 0 ? w.child[i] : w.first[i], w.child[i] >= 0 ? 0 : w.count[i], bound[i]);
        }
        continue;
      }
      // Else the kept children farthest first, so that the nearest is visited next (it mostly holds a
      // nearer face than the seeds).
      Entry kept[4];
      int k = 0;
      for (int i = 0; i < 4; ++i) {
        if (!(bound[i] <= node_limit) || !((moved_children >> i) & 1u)) continue;
        Entry x = w.child[i] >= 0 ? Entry{w.child[i], 0, bound[i]} : Entry{w.first[i], w.count[i], bound[i]};
        if (x.count == 0 && w.child[i] < 0) continue;  // an empty slot
        wide_tree::insert_farthest_first(kept, k, x, [](const Entry& y) { return y.d2; });
      }
      for (int j = 0; j < k; ++j) stack.push(kept[j].id, kept[j].count, kept[j].d2);
    }
  }
  if (num_pending > 0) offer_faces(pending, num_pending);
  if (want_nearest)
    for (int v : a.unreferenced) offer_vertex(v, positions_[static_cast<size_t>(v)]);

  assert(best_face >= 0);
  hit.distance = std::sqrt(best2);
  hit.point = best_point.point;
  hit.barycentric = best_point.barycentric;
  hit.face = best_face;
  hit.nearest_vertex = want_nearest ? vertex : -1;
  hit.nearest_vertex_distance = want_nearest ? std::sqrt(vertex2) : kInf;
  hit.outside = outside_at(p, hit.point, best_face, hit.barycentric);
}

}  // namespace crownlink
