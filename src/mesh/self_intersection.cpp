// Self-intersections of a triangle mesh. See self_intersection.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/mesh/self_intersection.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#ifdef __AVX__
#include <immintrin.h>
#endif

namespace crownlink {
namespace {

/// 6 × the signed volume of (a, b, c, d): > 0 when d is on the side of (a, b, c) its normal points to.
double orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).cross(c - a).dot(d - a);
}

/// Rounding noise of orient() on points spread over `scale` (mm): volumes below it count as zero, so a
/// vertex lying on another face (touching) is not reported as a crossing.
double noise(double scale) {
  return 1e-10 * scale * scale * scale;
}

double spread(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 lo = p.cwiseMin(q).cwiseMin(a).cwiseMin(b).cwiseMin(c);
  Vec3 hi = p.cwiseMax(q).cwiseMax(a).cwiseMax(b).cwiseMax(c);
  return (hi - lo).maxCoeff();
}

struct Box {
  Vec3 lo, hi;
  [[nodiscard]] bool overlaps(const Box& o) const {
    return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all();
  }
};

using CellKey = std::array<std::int64_t, 3>;

/// Eight lanes of all-ones or zero as eight bits (lane l: bit l), one instruction with AVX.
template <class Lanes>
unsigned lane_bits(const Lanes& lanes) {
  static_assert(sizeof(Lanes) == 32);
#ifdef __AVX__
  return static_cast<unsigned>(_mm256_movemask_ps(std::bit_cast<__m256>(lanes)));
#else
  unsigned bits = 0;
  for (int l = 0; l < 8; ++l) bits |= (lanes[l] != 0 ? 1u : 0u) << l;
  return bits;
#endif
}

/// Grid cells marked in a bitmap (a bit per cell, by linear index), each numbered by the marked cells
/// before it in grid order: the cells a search touching marked faces visits, numbered for a counting
/// sort over them. Its arrays are a scratch's.
class MarkedCells {
 public:
  MarkedCells(std::vector<std::uint64_t>& bits, std::vector<int>& rank, std::uint64_t cells)
      : bits_(bits), rank_(rank) {
    bits_.assign(static_cast<size_t>(cells / 64 + 1), 0);
  }
  void mark(std::uint64_t c) { bits_[c / 64] |= std::uint64_t{1} << (c % 64); }
  /// After the last mark(): numbers the marked cells.
  void number_them() {
    rank_.resize(bits_.size() + 1);
    rank_[0] = 0;
    for (size_t w = 0; w < bits_.size(); ++w) rank_[w + 1] = rank_[w] + std::popcount(bits_[w]);
  }
  [[nodiscard]] int count() const { return rank_.back(); }
  /// The number of cell c, or -1 when it is not marked.
  [[nodiscard]] int number(std::uint64_t c) const {
    const std::uint64_t word = bits_[c / 64], bit = std::uint64_t{1} << (c % 64);
    return (word & bit) != 0 ? rank_[c / 64] + std::popcount(word & (bit - 1)) : -1;
  }
  /// body(c) for every marked cell c, in grid order (so numbered 0, 1, ...).
  template <class Body>
  void for_each(Body&& body) const {
    for (size_t w = 0; w < bits_.size(); ++w)
      for (std::uint64_t bits = bits_[w]; bits != 0; bits &= bits - 1)
        body(static_cast<std::uint64_t>(64 * w + static_cast<size_t>(std::countr_zero(bits))));
  }

 private:
  std::vector<std::uint64_t>& bits_;
  std::vector<int>& rank_;  // per bitmap word, the marked cells before it
};

}  // namespace

bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const double eps = noise(spread(p, q, a, b, c));
  const double dp = orient(a, b, c, p), dq = orient(a, b, c, q);
  if (!((dp > eps && dq < -eps) || (dp < -eps && dq > eps))) return false;
  // The line through p, q passes a, b, c on one turning side each: the same sign for all three edges.
  const double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  return (s1 > eps && s2 > eps && s3 > eps) || (s1 < -eps && s2 < -eps && s3 < -eps);
}

/// The per-search arrays (#F or one per grid cell), kept between the searches of one scratch.
struct SelfIntersectionScratch::Buffers {
  std::vector<char> degenerate, done;
  std::vector<std::uint64_t> wanted;  // a bit per grid cell
  std::vector<int> rank;
  std::vector<Box> box;
  std::vector<CellKey> lo_cell, hi_cell, cell_key;
  std::vector<int> cell_face, count, fill, near, bucketed;  // bucketed: the faces with normals and float boxes
  std::vector<size_t> starts;
  std::vector<Vec3> normals;
  std::vector<std::array<float, 6>> fbox;
  std::vector<std::vector<std::pair<int, int>>> found, folds;  // per cell (cleared, their capacity kept)
  /// The grid of the last whole-mesh search, kept for find_self_intersections_moved(): its cells
  /// (count: per cell by linear index, the start of its faces in cell_face) and the faces moved since
  /// (`stale`: bucketed there at their old place; their current boxes and cells are in box, lo_cell and
  /// hi_cell like every other face's).
  struct KeptGrid {
    bool valid = false;
    int faces = 0;
    double per_cell = 0.0;
    CellKey first{}, last{};
    std::vector<char> stale;
    std::vector<int> stale_list;
  } kept;
  /// The faces around each vertex, for clean_fans(): kept while the faces are these.
  std::vector<Triangle> ring_faces;             // the faces the rings below were made for
  std::vector<int> ring_start, ring;            // per vertex, its 1-ring in the faces' turning order
  std::vector<char> ring_closed;                // per vertex: its ring closes (make_rings)
  std::vector<char> clean;                      // per vertex, per search: clean_fans()
  std::vector<int> moved_list, kept_cell_face;  // per search of find_self_intersections_moved()
  std::vector<size_t> kept_starts;
  std::vector<CellKey> kept_cell_key;
};

SelfIntersectionScratch::SelfIntersectionScratch() : buffers_(std::make_unique<Buffers>()) {}
SelfIntersectionScratch::~SelfIntersectionScratch() = default;
SelfIntersectionScratch::SelfIntersectionScratch(const SelfIntersectionScratch&) : SelfIntersectionScratch() {}
SelfIntersectionScratch& SelfIntersectionScratch::operator=(const SelfIntersectionScratch&) {
  return *this;
}

namespace {

/// Normals within acos(0.05) of a common direction: two of them are at most 180° − 2·asin(0.05) apart,
/// their cosine above −(1 − 2·0.05²) = −0.995 (clean_fans()).
constexpr double kCleanFanCosine = 0.05;
constexpr double kCleanFanFoldCosine = 0.995;

/// Per vertex s, its 1-ring in the order its faces turn (each face (s, a, c) in its own order turns from
/// a to c) as the run [ring_start[s], ring_start[s + 1]) of `ring`, one corner per face; ring_closed[s]
/// is 0 where the faces around s do not close in one cycle (a boundary or non-manifold vertex, a
/// degenerate face). Made again only when the faces differ from the last call's.
void make_rings(const TriMesh& mesh, SelfIntersectionScratch::Buffers& b) {
  if (b.ring_faces == mesh.faces && b.ring_start.size() == static_cast<size_t>(mesh.num_vertices()) + 1) return;
  const int nv = mesh.num_vertices(), nf = mesh.num_faces();
  std::vector<int>& start = b.ring_start;
  start.assign(static_cast<size_t>(nv) + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++start[static_cast<size_t>(mesh.faces[f][k]) + 1];
  for (int i = 0; i < nv; ++i) start[static_cast<size_t>(i) + 1] += start[static_cast<size_t>(i)];
  std::vector<int> fan(static_cast<size_t>(start.back())), fill(start.begin(), start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) fan[static_cast<size_t>(fill[static_cast<size_t>(mesh.faces[f][k])]++)] = f;
  b.ring.resize(fan.size());
  b.ring_closed.resize(static_cast<size_t>(nv));
  parallel_for(nv, [&](int s) {
    const auto first = static_cast<size_t>(start[static_cast<size_t>(s)]);
    const int k = start[static_cast<size_t>(s) + 1] - start[static_cast<size_t>(s)];
    auto after = [&](int f, int& a, int& c) {  // the corners after s in face f
      const Triangle& t = mesh.faces[f];
      const int j = t[0] == s ? 0 : (t[1] == s ? 1 : 2);
      a = t[(j + 1) % 3];
      c = t[(j + 2) % 3];
      return a != s && c != s && a != c;
    };
    // From face 0's a, each next corner is the c of the face whose a is the last one; closed when that
    // takes k distinct corners back to the first.
    int a0 = 0, last = 0;
    bool closed = k >= 3 && after(fan[first], a0, last);
    if (closed) b.ring[first] = a0;
    for (int step = 1; closed && step < k; ++step) {
      b.ring[first + static_cast<size_t>(step)] = last;
      int found = -1;
      for (int q = 0; q < k; ++q) {
        int a = 0, c = 0;
        if (after(fan[first + static_cast<size_t>(q)], a, c) && a == last) {
          if (found >= 0) closed = false;  // two faces leave the same edge: not one fan
          found = c;
        }
      }
      closed = closed && found >= 0;
      last = found;
    }
    closed = closed && last == a0;
    for (int i = 0; closed && i < k; ++i)  // k distinct corners: each face once
      for (int j = i + 1; j < k; ++j)
        if (b.ring[first + static_cast<size_t>(i)] == b.ring[first + static_cast<size_t>(j)]) closed = false;
    b.ring_closed[static_cast<size_t>(s)] = closed ? 1 : 0;
  });
  b.ring_faces = mesh.faces;
}

/// Per vertex (b.clean), whether the faces around it provably neither cross nor fold onto each other:
/// they close around it in one ring, every face normal is within acos(0.05) of their sum d, and seen
/// along d they wind around it once. Their views along d then tile the plane around the vertex exactly
/// once, so two of them sharing only the vertex meet only there (a crossing point would be seen in
/// both), and two sharing an edge are not folded (their normals are not nearly opposite). Every test has
/// a margin far above rounding: the pairs of a clean fan are pairs the exact tests reject.
void clean_fans(const TriMesh& mesh, SelfIntersectionScratch::Buffers& b) {
  make_rings(mesh, b);
  const int nv = mesh.num_vertices();
  const std::vector<Vec3>& x = mesh.vertices;
  b.clean.resize(static_cast<size_t>(nv));
  parallel_for(nv, [&](int s) {
    const int first = b.ring_start[static_cast<size_t>(s)], k = b.ring_start[static_cast<size_t>(s) + 1] - first;
    constexpr int kMaxRing = 16;
    b.clean[static_cast<size_t>(s)] = 0;
    if (!b.ring_closed[static_cast<size_t>(s)] || k > kMaxRing) return;
    Vec3 e[kMaxRing], n[kMaxRing];
    for (int i = 0; i < k; ++i)
      e[i] = x[static_cast<size_t>(b.ring[static_cast<size_t>(first) + static_cast<size_t>(i)])] -
             x[static_cast<size_t>(s)];
    Vec3 d = Vec3::Zero();
    for (int i = 0; i < k; ++i) d += n[i] = e[i].cross(e[(i + 1) % k]);
    const double d2 = d.squaredNorm();
    for (int i = 0; i < k; ++i) {
      const double along = n[i].dot(d);
      if (!(along > 0.0 && along * along > kCleanFanCosine * kCleanFanCosine * n[i].squaredNorm() * d2)) return;
    }
    // The winding around s seen along d, in quadrants: each face turns by less than a half turn (its
    // normal is on d's side), so it passes 0, 1 or 2 quadrant boundaries, and a ring winding once passes
    // 4. A ring corner too near a boundary is not decided: not clean.
    const Vec3 u = d.unitOrthogonal(), w = d.normalized().cross(u);
    int q[kMaxRing];
    for (int i = 0; i < k; ++i) {
      const double pu = e[i].dot(u), pw = e[i].dot(w), margin2 = 1e-18 * e[i].squaredNorm();
      if (!(pu * pu > margin2 && pw * pw > margin2)) return;
      q[i] = pu > 0 ? (pw > 0 ? 0 : 3) : (pw > 0 ? 1 : 2);
    }
    int quadrants = 0;
    for (int i = 0; i < k; ++i) {
      const int turn = (q[(i + 1) % k] - q[i] + 4) % 4;
      if (turn == 3) return;  // not possible with the normals above: not decided
      quadrants += turn;
    }
    b.clean[static_cast<size_t>(s)] = quadrants == 4 ? 1 : 0;
  });
}

/// The pair phase of a search:/// The pair phase of a search: every pair of faces (one of them marked when `only` is
/// given) bucketed together in one of the cells [starts[c], starts[c + 1]) of `cell_face` (cell c is cell_key[c]),
/// found in the cell holding the low corner of their boxes' overlap. b.box, b.lo_cell and b.degenerate hold every
/// bucketed face's box, low cell and flag.
SelfIntersections pairs_in_cells(const TriMesh& mesh, const SelfIntersectionOptions& options, const char* only,
                                 SelfIntersectionScratch::Buffers& b, const std::vector<int>& cell_face,
                                 const std::vector<size_t>& starts, const std::vector<CellKey>& cell_key) {
  const int nf = mesh.num_faces();
  const std::vector<Vec3>& v = mesh.vertices;
  const std::vector<char>& degenerate = b.degenerate;
  const std::vector<Box>& box = b.box;
  const std::vector<CellKey>& lo_cell = b.lo_cell;
  SelfIntersections result;
  auto shared = [&](int f, int g, std::array<int, 3>& fi, std::array<int, 3>& gi) {
    int n = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (mesh.faces[f][a] == mesh.faces[g][b]) {
          fi[n] = a;
          gi[n] = b;
          ++n;
        }
    return n;
  };
  auto corner = [&](int f, int k) -> const Vec3& { return v[mesh.faces[f][k]]; };
  auto edge_crosses = [&](int f, int k, int g) {  // edge k → k+1 of f against face g
    return segment_crosses_triangle(corner(f, k), corner(f, (k + 1) % 3), corner(g, 0), corner(g, 1), corner(g, 2));
  };
  // Per face bucketed, computed once (each meets dozens of others): its (unnormalized) normal, and its
  // box again as floats rounded outward (moved by more than half a float ulp first) for the cells' pair
  // loops: a float test that says "apart" is right, so only the pairs it passes are tested in double, and
  // a fixed run of eight boxes at a time vectorizes (the double tests through the box array were most of
  // the search in crowded cells).
  std::vector<Vec3>& normals = b.normals;
  std::vector<std::array<float, 6>>& fbox = b.fbox;
  normals.resize(static_cast<size_t>(nf));
  fbox.resize(static_cast<size_t>(nf));
  {
    std::vector<char>& done = b.done;
    std::vector<int>& bucketed = b.bucketed;
    bucketed.clear();
    if (only) {
      done.assign(static_cast<size_t>(nf), 0);
      for (int f : cell_face)
        if (!done[static_cast<size_t>(f)]) {
          done[static_cast<size_t>(f)] = 1;
          bucketed.push_back(f);
        }
    } else {  // every face but the degenerate ones
      for (int f = 0; f < nf; ++f)
        if (!degenerate[f]) bucketed.push_back(f);
    }
    auto below = [](double x) { return static_cast<float>(x - (std::abs(x) * 0x1p-22 + 1e-30)); };
    auto above = [](double x) { return static_cast<float>(x + (std::abs(x) * 0x1p-22 + 1e-30)); };
    parallel_for(static_cast<int>(bucketed.size()), [&](int i) {
      const int f = bucketed[static_cast<size_t>(i)];
      normals[static_cast<size_t>(f)] = (corner(f, 1) - corner(f, 0)).cross(corner(f, 2) - corner(f, 0));
      for (int k = 0; k < 3; ++k) {
        fbox[static_cast<size_t>(f)][k] = below(box[f].lo[k]);
        fbox[static_cast<size_t>(f)][3 + k] = above(box[f].hi[k]);
      }
    });
  }
  auto normal = [&](int f) -> const Vec3& { return normals[static_cast<size_t>(f)]; };
  // The corners of g not shared with f all on one side of f's plane, beyond rounding.
  auto one_side = [&](int f, int g) {
    const Vec3& a = corner(f, 0);
    const Vec3& n = normal(f);
    const double scale = (box[f].hi - box[f].lo).cwiseMax(box[g].hi - box[g].lo).maxCoeff();
    const double eps = 1e-10 * scale * scale * scale;
    int above = 0, below = 0;
    for (int k = 0; k < 3; ++k) {
      const int vg = mesh.faces[g][k];
      if (vg == mesh.faces[f][0] || vg == mesh.faces[f][1] || vg == mesh.faces[f][2]) continue;
      const double d = n.dot(v[vg] - a);
      if (d > eps)
        ++above;
      else if (d < -eps)
        ++below;
      else
        return false;  // on the plane (or nearly): decide by the exact tests
    }
    return above == 0 || below == 0;
  };

  // Whole-mesh searches: a pair of faces sharing a vertex with a clean fan (clean_fans()) is rejected
  // without a test (most candidate pairs are neighbours around a vertex); one sharing an edge with such
  // a vertex too when only nearly flat folds count.
  const bool by_fans = only == nullptr;
  const bool clean_edges_unfolded = options.fold_cosine >= kCleanFanFoldCosine;
  if (by_fans) clean_fans(mesh, b);
  const std::vector<char>& clean = b.clean;
  const int cells = static_cast<int>(starts.size()) - 1;
  std::vector<std::vector<std::pair<int, int>>>&found = b.found, &folds = b.folds;
  for (auto* per_cell : {&found, &folds}) {
    if (per_cell->size() > static_cast<size_t>(cells)) per_cell->resize(static_cast<size_t>(cells));
    for (auto& list : *per_cell) list.clear();
    per_cell->resize(static_cast<size_t>(cells));
  }
  constexpr int kRun = 8;
  parallel_for(
      cells,
      [&](int c) {
        const size_t b = starts[c], e = starts[c + 1];
        if (only &&
            std::none_of(cell_face.begin() + static_cast<std::ptrdiff_t>(b),
                         cell_face.begin() + static_cast<std::ptrdiff_t>(e), [&](int f) { return only[f] != 0; }))
          return;
        const CellKey& here = cell_key[static_cast<size_t>(c)];
        auto consider = [&](int f, int g) {
          if (only && !only[f] && !only[g]) return;
          if (f > g) std::swap(f, g);
          if (!box[f].overlaps(box[g])) return;
#ifndef NDEBUG
          for (int k = 0; k < 3; ++k)  // the pair's cell (the run's test above)
            assert(std::max(lo_cell[static_cast<size_t>(f)][k], lo_cell[static_cast<size_t>(g)][k]) == here[k]);
#endif
          std::array<int, 3> fi{}, gi{};
          const int n = shared(f, g, fi, gi);
          // Möller's early out: the corners of one face (other than shared ones) all strictly on one
          // side of the other's plane cannot cross it. Rejects nearly every neighbouring pair.
          if (n < 2 && (one_side(f, g) || one_side(g, f))) return;
          bool crossing = false;
          if (n == 0) {
            for (int k = 0; k < 3 && !crossing; ++k) crossing = edge_crosses(f, k, g) || edge_crosses(g, k, f);
          } else if (n == 1) {
            // Sharing corner s, they cross beyond it only through the edge opposite s of one of them.
            crossing = edge_crosses(f, (fi[0] + 1) % 3, g) || edge_crosses(g, (gi[0] + 1) % 3, f);
          } else if (n == 2) {
            const Vec3& normal_f = normal(f);
            const Vec3& normal_g = normal(g);
            const double len = normal_f.norm() * normal_g.norm();
            if (len > 0 && normal_f.dot(normal_g) < -options.fold_cosine * len) folds[c].push_back({f, g});
            return;
          } else {
            return;  // the same three vertices: a duplicate face, which mesh facts report
          }
          if (crossing) found[c].push_back({f, g});
        };
        // The cell's boxes side by side, padded with a run of empty ones; pairs in the order (i, j > i).
        // Each pair once: in the cell holding the low corner of the overlap of their boxes (cell_of is
        // monotone in each coordinate, so that cell is the larger of their low corners' cells). Both low
        // corners' cells are at most this one, so that holds when on every axis one of them is this
        // cell's: `at` has bit k set when the face's low corner is in this cell's slab along axis k.
        const int m = static_cast<int>(e - b);
        thread_local std::vector<float> lo[3], hi[3];
        thread_local std::vector<std::int32_t> at;
        at.assign(static_cast<size_t>(m) + kRun, 0);
        for (int i = 0; i < m; ++i) {
          const CellKey& lc = lo_cell[static_cast<size_t>(cell_face[b + static_cast<size_t>(i)])];
          at[static_cast<size_t>(i)] =
              (lc[0] == here[0] ? 1 : 0) | (lc[1] == here[1] ? 2 : 0) | (lc[2] == here[2] ? 4 : 0);
        }
        const std::int32_t* ap = at.data();
        // The cell's faces' corners, and which of them have clean fans (bit k: corner k), side by side.
        thread_local std::vector<Triangle> corners;
        thread_local std::vector<unsigned char> clean_corners;
        if (by_fans) {
          corners.resize(static_cast<size_t>(m));
          clean_corners.resize(static_cast<size_t>(m));
          for (int i = 0; i < m; ++i) {
            const Triangle& t = mesh.faces[cell_face[b + static_cast<size_t>(i)]];
            corners[static_cast<size_t>(i)] = t;
            clean_corners[static_cast<size_t>(i)] =
                static_cast<unsigned char>(clean[static_cast<size_t>(t[0])] | (clean[static_cast<size_t>(t[1])] << 1) |
                                           (clean[static_cast<size_t>(t[2])] << 2));
          }
        }
        const Triangle* const cell_corners = corners.data();
        const unsigned char* const cell_clean = clean_corners.data();
        // The faces at i and j share a vertex with a clean fan: no test needed.
        auto proven_apart = [&](int i, int j) {
          const Triangle &ti = cell_corners[i], &tj = cell_corners[j];
          int n = 0;
          bool at_clean = false;
          for (int p = 0; p < 3; ++p) {
            const bool shared = ti[p] == tj[0] || ti[p] == tj[1] || ti[p] == tj[2];
            n += shared ? 1 : 0;
            at_clean |= shared && ((cell_clean[i] >> p) & 1) != 0;
          }
          return at_clean && (n == 1 || (n == 2 && clean_edges_unfolded));
        };
        for (int k = 0; k < 3; ++k) {
          lo[k].assign(static_cast<size_t>(m) + kRun, std::numeric_limits<float>::infinity());
          hi[k].assign(static_cast<size_t>(m) + kRun, -std::numeric_limits<float>::infinity());
          for (int i = 0; i < m; ++i) {
            const std::array<float, 6>& fb = fbox[static_cast<size_t>(cell_face[b + static_cast<size_t>(i)])];
            lo[k][static_cast<size_t>(i)] = fb[k];
            hi[k][static_cast<size_t>(i)] = fb[3 + k];
          }
        }
        const float *lx = lo[0].data(), *ly = lo[1].data(), *lz = lo[2].data();
        const float *hx = hi[0].data(), *hy = hi[1].data(), *hz = hi[2].data();
        // Eight lanes as a GCC/Clang vector (the plain loop over lanes was compiled one lane at a time).
        using Floats = float __attribute__((vector_size(4 * kRun)));
        using Ints = std::int32_t __attribute__((vector_size(4 * kRun)));
        auto floats_at = [](const float* p) {
          Floats r;
          std::memcpy(&r, p, sizeof r);
          return r;
        };
        auto ints_at = [](const std::int32_t* p) {
          Ints r;
          std::memcpy(&r, p, sizeof r);
          return r;
        };
        for (int i = 0; i < m; ++i) {
          const Floats ilx = Floats{} + lx[i], ily = Floats{} + ly[i], ilz = Floats{} + lz[i];
          const Floats ihx = Floats{} + hx[i], ihy = Floats{} + hy[i], ihz = Floats{} + hz[i];
          const Ints ai = Ints{} + ap[i], all = Ints{} + 7;
          for (int j0 = i + 1; j0 < m; j0 += kRun) {
            const Ints hit = (floats_at(lx + j0) <= ihx) & (ilx <= floats_at(hx + j0)) & (floats_at(ly + j0) <= ihy) &
                             (ily <= floats_at(hy + j0)) & (floats_at(lz + j0) <= ihz) & (ilz <= floats_at(hz + j0)) &
                             ((ai | ints_at(ap + j0)) == all);
            const unsigned word0 = lane_bits(hit);  // the run's eight flags: most runs have none
            for (unsigned word = word0; word != 0; word &= word - 1) {
              const int l = std::countr_zero(word);
              if (by_fans && proven_apart(i, j0 + l)) continue;
              consider(cell_face[b + static_cast<size_t>(i)], cell_face[b + static_cast<size_t>(j0 + l)]);
            }
          }
        }
      },
      64);
  std::vector<int> faces;
  for (int c = 0; c < cells; ++c) {
    result.folded_edges += static_cast<int>(folds[c].size());
    for (const auto& [f, g] : folds[c]) {
      faces.push_back(f);
      faces.push_back(g);
      result.folded_pairs.emplace_back(f, g);
    }
    for (const auto& p : found[c]) {
      if (static_cast<int>(result.pairs.size()) >= options.max_pairs) {
        result.truncated = true;
        break;
      }
      result.pairs.push_back(p);
    }
  }
  std::sort(result.pairs.begin(), result.pairs.end());
  std::sort(result.folded_pairs.begin(), result.folded_pairs.end());
  for (const auto& [f, g] : result.pairs) {
    faces.push_back(f);
    faces.push_back(g);
  }
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  result.faces = std::move(faces);
  return result;
}

/// find_self_intersections(), or with `only` (#F) the pairs with at least one marked face. The arrays
/// live in `b` (every entry a search reads it writes first).
SelfIntersections search(const TriMesh& mesh, const SelfIntersectionOptions& options, const char* only,
                         SelfIntersectionScratch::Buffers& b) {
  if (options.max_pairs < 1) throw InputError("self-intersections: max_pairs must be at least 1");
  const int nf = mesh.num_faces();
  const std::vector<Vec3>& v = mesh.vertices;
  SelfIntersections result;
  b.kept.valid = false;           // until a whole-mesh search below keeps its grid
  for (int f = 0; f < nf; ++f) {  // in order: the error names the first such face
    const Triangle& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= mesh.num_vertices())
        throw InputError("self-intersections: face " + std::to_string(f) + " indexes a missing vertex");
  }
  std::vector<char>& degenerate = b.degenerate;
  std::vector<Box>& box = b.box;
  degenerate.resize(static_cast<size_t>(nf));
  box.resize(static_cast<size_t>(nf));
  parallel_for(nf, [&](int f) {
    const Triangle& t = mesh.faces[f];
    degenerate[f] = t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
    if (!degenerate[f])
      box[f] = {v[t[0]].cwiseMin(v[t[1]]).cwiseMin(v[t[2]]), v[t[0]].cwiseMax(v[t[1]]).cwiseMax(v[t[2]])};
  });
  double extent = 0.0;  // summed in face order: the same grid whatever the threads
  int counted = 0;
  for (int f = 0; f < nf; ++f)
    if (!degenerate[f]) {
      extent += (box[f].hi - box[f].lo).maxCoeff();
      ++counted;
    }
  if (counted == 0) return result;
  // Cells about twice a face's size: a face spans a few cells, a cell holds a few dozen faces. Any
  // cell_of monotone in each coordinate gives the same pairs (the pair loop below relies on no more).
  const double cell = std::max(2.0 * extent / counted, 1e-9), per_cell = 1.0 / cell;
  auto cell_of = [&](const Vec3& p) {
    return CellKey{static_cast<std::int64_t>(std::floor(p.x() * per_cell)),
                   static_cast<std::int64_t>(std::floor(p.y() * per_cell)),
                   static_cast<std::int64_t>(std::floor(p.z() * per_cell))};
  };
  // Bucket the faces by cell: (cell, face) entries in (cell, face) order, as per-cell runs
  // [starts[c], starts[c + 1]) of cell_face, cell c being cell_key[c]. On a grid of manageable size
  // (every tooth) by a counting sort over the cells' linear index, which keeps that order; otherwise
  // by sorting the entries.
  CellKey first = {INT64_MAX, INT64_MAX, INT64_MAX}, last = {INT64_MIN, INT64_MIN, INT64_MIN};
  // The cells of each face's box's low and high corners, computed once (a multiplication and a floor per
  // coordinate, which the bucketing passes below would otherwise repeat).
  std::vector<CellKey>&lo_cell = b.lo_cell, &hi_cell = b.hi_cell;
  lo_cell.resize(static_cast<size_t>(nf));
  hi_cell.resize(static_cast<size_t>(nf));
  parallel_for(nf, [&](int f) {
    if (degenerate[f]) return;
    lo_cell[static_cast<size_t>(f)] = cell_of(box[f].lo);
    hi_cell[static_cast<size_t>(f)] = cell_of(box[f].hi);
  });
  for (int f = 0; f < nf; ++f) {
    if (degenerate[f]) continue;
    const CellKey &lo = lo_cell[static_cast<size_t>(f)], &hi = hi_cell[static_cast<size_t>(f)];
    for (int k = 0; k < 3; ++k) {
      first[k] = std::min(first[k], lo[k]);
      last[k] = std::max(last[k], hi[k]);
    }
  }
  std::vector<int>& cell_face = b.cell_face;
  std::vector<size_t>& starts = b.starts;
  std::vector<CellKey>& cell_key = b.cell_key;
  cell_face.clear();
  starts.clear();
  cell_key.clear();
  const double dims[3] = {static_cast<double>(last[0] - first[0] + 1), static_cast<double>(last[1] - first[1] + 1),
                          static_cast<double>(last[2] - first[2] + 1)};
  const double grid_cells = dims[0] * dims[1] * dims[2];
  if (grid_cells <= 8.0 * counted + 4096.0) {
    const std::int64_t ny = last[1] - first[1] + 1, nz = last[2] - first[2] + 1;
    auto linear = [&](const CellKey& k) {  // >= 0
      return static_cast<std::uint64_t>(((k[0] - first[0]) * ny + (k[1] - first[1])) * nz + (k[2] - first[2]));
    };
    auto for_each_cell = [&](int f, auto&& body) {
      const CellKey &lo = lo_cell[static_cast<size_t>(f)], &hi = hi_cell[static_cast<size_t>(f)];
      for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t z = lo[2]; z <= hi[2]; ++z) body(linear(CellKey{x, y, z}));
    };
    auto key_of = [&](std::int64_t lin) {
      return CellKey{first[0] + lin / (ny * nz), first[1] + (lin / nz) % ny, first[2] + lin % nz};
    };
    if (only) {
      // Just the cells a marked face touches get their faces (every pair with a marked face meets in one
      // of them; the other cells would be skipped below). Those cells as a bitmap, numbered in grid order
      // by the set bits before them, and the same counting sort over their numbers: a search after a
      // small move costs a pass over the faces' cell ranges, not the passes over every grid cell below.
      MarkedCells wanted(b.wanted, b.rank, static_cast<std::uint64_t>(grid_cells));
      CellKey wanted_lo = last, wanted_hi = first;  // the cells' bounding box
      for (int f = 0; f < nf; ++f)
        if (!degenerate[f] && only[f]) {
          for_each_cell(f, [&](std::uint64_t c) { wanted.mark(c); });
          for (int k = 0; k < 3; ++k) {
            wanted_lo[k] = std::min(wanted_lo[k], lo_cell[static_cast<size_t>(f)][k]);
            wanted_hi[k] = std::max(wanted_hi[k], hi_cell[static_cast<size_t>(f)][k]);
          }
        }
      // The faces that may touch a wanted cell: their cells overlap the wanted cells' box.
      std::vector<int>& near = b.near;
      near.clear();
      for (int f = 0; f < nf; ++f) {
        if (degenerate[f]) continue;
        const CellKey &lo = lo_cell[static_cast<size_t>(f)], &hi = hi_cell[static_cast<size_t>(f)];
        if (lo[0] <= wanted_hi[0] && wanted_lo[0] <= hi[0] && lo[1] <= wanted_hi[1] && wanted_lo[1] <= hi[1] &&
            lo[2] <= wanted_hi[2] && wanted_lo[2] <= hi[2])
          near.push_back(f);
      }
      wanted.number_them();
      std::vector<int>& count = b.count;
      count.assign(static_cast<size_t>(wanted.count()) + 1, 0);
      for (int f : near)
        for_each_cell(f, [&](std::uint64_t c) {
          if (const int n = wanted.number(c); n >= 0) ++count[static_cast<size_t>(n) + 1];
        });
      for (size_t n = 1; n < count.size(); ++n) count[n] += count[n - 1];
      cell_face.resize(static_cast<size_t>(count.back()));
      std::vector<int>& fill = b.fill;
      fill.assign(count.begin(), count.end() - 1);
      for (int f : near)
        for_each_cell(f, [&](std::uint64_t c) {
          if (const int n = wanted.number(c); n >= 0)
            cell_face[static_cast<size_t>(fill[static_cast<size_t>(n)]++)] = f;
        });
      size_t n = 0;  // the wanted cells in grid order; each holds the marked face that set its bit
      wanted.for_each([&](std::uint64_t c) {
        assert(count[n + 1] > count[n]);
        starts.push_back(static_cast<size_t>(count[n]));
        cell_key.push_back(key_of(static_cast<std::int64_t>(c)));
        ++n;
      });
    } else {
      std::vector<int>& count = b.count;
      count.assign(static_cast<size_t>(grid_cells) + 1, 0);
      for (int f = 0; f < nf; ++f)
        if (!degenerate[f]) for_each_cell(f, [&](std::uint64_t c) { ++count[c + 1]; });
      for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
      cell_face.resize(static_cast<size_t>(count.back()));
      std::vector<int>& fill = b.fill;
      fill.assign(count.begin(), count.end() - 1);
      for (int f = 0; f < nf; ++f)
        if (!degenerate[f]) for_each_cell(f, [&](std::uint64_t c) { cell_face[static_cast<size_t>(fill[c]++)] = f; });
      for (size_t c = 0; c + 1 < count.size(); ++c) {
        if (count[c + 1] == count[c]) continue;
        starts.push_back(static_cast<size_t>(count[c]));
        cell_key.push_back(key_of(static_cast<std::int64_t>(c)));
      }
      // count and cell_face stay as they are (the pair phase reads cell_face only) until the next search.
      SelfIntersectionScratch::Buffers::KeptGrid& kept = b.kept;
      kept.valid = true;
      kept.faces = nf;
      kept.per_cell = per_cell;
      kept.first = first;
      kept.last = last;
      kept.stale.assign(static_cast<size_t>(nf), 0);
      kept.stale_list.clear();
    }
  } else {
    std::vector<std::pair<CellKey, int>> entries;
    entries.reserve(static_cast<size_t>(counted) * 4);
    for (int f = 0; f < nf; ++f) {
      if (degenerate[f]) continue;
      const CellKey &lo = lo_cell[static_cast<size_t>(f)], &hi = hi_cell[static_cast<size_t>(f)];
      for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t z = lo[2]; z <= hi[2]; ++z) entries.emplace_back(CellKey{x, y, z}, f);
    }
    std::sort(entries.begin(), entries.end());
    for (size_t i = 0; i < entries.size(); ++i) {
      if (i == 0 || entries[i].first != entries[i - 1].first) {
        starts.push_back(i);
        cell_key.push_back(entries[i].first);
      }
      cell_face.push_back(entries[i].second);
    }
  }
  starts.push_back(cell_face.size());

  return pairs_in_cells(mesh, options, only, b, cell_face, starts, cell_key);
}

/// find_self_intersections_moved(): the search touching the `moved` faces on the grid the last
/// whole-mesh search kept (any cell map monotone in each coordinate finds the same pairs, so the old
/// grid, clamped to its range, serves), with only the moved faces' boxes and cells computed again. A
/// cell's faces are the kept ones not moved since and the moved ones now touching it.
SelfIntersections search_moved(const TriMesh& mesh, const SelfIntersectionOptions& options, const char* moved,
                               SelfIntersectionScratch::Buffers& b) {
  SelfIntersectionScratch::Buffers::KeptGrid& kept = b.kept;
  const int nf = mesh.num_faces();
  if (!kept.valid || kept.faces != nf) return search(mesh, options, moved, b);
  if (options.max_pairs < 1) throw InputError("self-intersections: max_pairs must be at least 1");
  for (int f = 0; f < nf; ++f) {  // as search(): the error names the first such face
    const Triangle& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= mesh.num_vertices())
        throw InputError("self-intersections: face " + std::to_string(f) + " indexes a missing vertex");
  }
  const std::vector<Vec3>& v = mesh.vertices;
  const CellKey first = kept.first, last = kept.last;
  const double per_cell = kept.per_cell;
  auto cell_of = [&](const Vec3& p) {
    CellKey k;
    for (int a = 0; a < 3; ++a) {
      // Clamped in double, so that a face moved far from the grid lands in its border cells (and a
      // coordinate that is not a number in the first).
      const double c = std::floor(p[a] * per_cell);
      k[a] = !(c > static_cast<double>(first[a])) ? first[a]
             : c >= static_cast<double>(last[a])  ? last[a]
                                                  : static_cast<std::int64_t>(c);
    }
    return k;
  };
  std::vector<int>& moved_list = b.moved_list;
  moved_list.clear();
  for (int f = 0; f < nf; ++f)
    if (moved[f] && !b.degenerate[f]) moved_list.push_back(f);
  const int nm = static_cast<int>(moved_list.size());
  parallel_for(nm, [&](int i) {
    const int f = moved_list[static_cast<size_t>(i)];
    const Triangle& t = mesh.faces[f];
    b.box[f] = {v[t[0]].cwiseMin(v[t[1]]).cwiseMin(v[t[2]]), v[t[0]].cwiseMax(v[t[1]]).cwiseMax(v[t[2]])};
    b.lo_cell[static_cast<size_t>(f)] = cell_of(b.box[f].lo);
    b.hi_cell[static_cast<size_t>(f)] = cell_of(b.box[f].hi);
  });
  for (int f : moved_list)
    if (!kept.stale[static_cast<size_t>(f)]) {
      kept.stale[static_cast<size_t>(f)] = 1;
      kept.stale_list.push_back(f);
    }
  const std::int64_t ny = last[1] - first[1] + 1, nz = last[2] - first[2] + 1;
  const auto grid_cells = static_cast<std::uint64_t>((last[0] - first[0] + 1) * ny * nz);
  auto linear = [&](const CellKey& k) {
    return static_cast<std::uint64_t>(((k[0] - first[0]) * ny + (k[1] - first[1])) * nz + (k[2] - first[2]));
  };
  auto for_each_cell = [&](int f, auto&& body) {
    const CellKey &lo = b.lo_cell[static_cast<size_t>(f)], &hi = b.hi_cell[static_cast<size_t>(f)];
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z) body(linear(CellKey{x, y, z}));
  };
  std::vector<int>&count = b.count, &cell_face = b.cell_face;  // the kept cells
  if (4 * kept.stale_list.size() > static_cast<size_t>(nf)) {
    // A quarter of the faces bucketed at old places: every face again, on the same grid.
    count.assign(static_cast<size_t>(grid_cells) + 1, 0);
    for (int f = 0; f < nf; ++f)
      if (!b.degenerate[f]) for_each_cell(f, [&](std::uint64_t c) { ++count[c + 1]; });
    for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    cell_face.resize(static_cast<size_t>(count.back()));
    b.fill.assign(count.begin(), count.end() - 1);
    for (int f = 0; f < nf; ++f)
      if (!b.degenerate[f]) for_each_cell(f, [&](std::uint64_t c) { cell_face[static_cast<size_t>(b.fill[c]++)] = f; });
    for (int f : kept.stale_list) kept.stale[static_cast<size_t>(f)] = 0;
    kept.stale_list.clear();
  }
  // The cells a moved face touches, as a bitmap numbered in grid order (as in search()).
  MarkedCells wanted(b.wanted, b.rank, grid_cells);
  for (int f : moved_list) for_each_cell(f, [&](std::uint64_t c) { wanted.mark(c); });
  wanted.number_them();
  // Each wanted cell's faces: its kept faces not moved since, then the moved ones touching it.
  std::vector<int>& per_wanted = b.fill;  // counts, then starts
  per_wanted.assign(static_cast<size_t>(wanted.count()) + 1, 0);
  std::vector<int>& cells = b.near;  // the wanted cells' linear indices, in grid order
  cells.clear();
  wanted.for_each([&](std::uint64_t c) { cells.push_back(static_cast<int>(c)); });
  // search() keeps only grids of at most 8 cells per face (+ 4096).
  assert(grid_cells <= static_cast<std::uint64_t>(std::numeric_limits<int>::max()));
  for (size_t n = 0; n < cells.size(); ++n)
    for (int e = count[static_cast<size_t>(cells[n])]; e < count[static_cast<size_t>(cells[n]) + 1]; ++e)
      per_wanted[n + 1] += kept.stale[static_cast<size_t>(cell_face[static_cast<size_t>(e)])] ? 0 : 1;
  for (int f : kept.stale_list)
    if (!b.degenerate[f])
      for_each_cell(f, [&](std::uint64_t c) {
        if (const int n = wanted.number(c); n >= 0) ++per_wanted[static_cast<size_t>(n) + 1];
      });
  for (size_t n = 1; n < per_wanted.size(); ++n) per_wanted[n] += per_wanted[n - 1];
  std::vector<int>& kept_cell_face = b.kept_cell_face;
  std::vector<size_t>& kept_starts = b.kept_starts;
  std::vector<CellKey>& kept_cell_key = b.kept_cell_key;
  kept_cell_face.resize(static_cast<size_t>(per_wanted.back()));
  kept_starts.assign(per_wanted.begin(), per_wanted.end());
  for (size_t n = 0; n < cells.size(); ++n) {
    int next = per_wanted[n];
    for (int e = count[static_cast<size_t>(cells[n])]; e < count[static_cast<size_t>(cells[n]) + 1]; ++e) {
      const int f = cell_face[static_cast<size_t>(e)];
      if (!kept.stale[static_cast<size_t>(f)]) kept_cell_face[static_cast<size_t>(next++)] = f;
    }
    per_wanted[n] = next;
  }
  for (int f : kept.stale_list)
    if (!b.degenerate[f])
      for_each_cell(f, [&](std::uint64_t c) {
        if (const int n = wanted.number(c); n >= 0)
          kept_cell_face[static_cast<size_t>(per_wanted[static_cast<size_t>(n)]++)] = f;
      });
  kept_cell_key.clear();
  for (int c : cells) {
    const auto lin = static_cast<std::int64_t>(c);
    kept_cell_key.push_back(CellKey{first[0] + lin / (ny * nz), first[1] + (lin / nz) % ny, first[2] + lin % nz});
  }
  return pairs_in_cells(mesh, options, moved, b, kept_cell_face, kept_starts, kept_cell_key);
}

}  // namespace

SelfIntersections find_self_intersections(const TriMesh& mesh, const SelfIntersectionOptions& options,
                                          SelfIntersectionScratch* scratch) {
  SelfIntersectionScratch::Buffers local;
  return search(mesh, options, nullptr, scratch ? scratch->buffers() : local);
}

SelfIntersections find_self_intersections_touching(const TriMesh& mesh, std::span<const char> only,
                                                   const SelfIntersectionOptions& options,
                                                   SelfIntersectionScratch* scratch) {
  if (static_cast<int>(only.size()) != mesh.num_faces())
    throw InputError("self-intersections: the face marks have " + std::to_string(only.size()) + " entries for " +
                     std::to_string(mesh.num_faces()) + " faces");
  SelfIntersectionScratch::Buffers local;
  return search(mesh, options, only.data(), scratch ? scratch->buffers() : local);
}

SelfIntersections find_self_intersections_moved(const TriMesh& mesh, std::span<const char> moved,
                                                const SelfIntersectionOptions& options,
                                                SelfIntersectionScratch& scratch) {
  if (static_cast<int>(moved.size()) != mesh.num_faces())
    throw InputError("self-intersections: the face marks have " + std::to_string(moved.size()) + " entries for " +
                     std::to_string(mesh.num_faces()) + " faces");
  return search_moved(mesh, options, moved.data(), scratch.buffers());
}

json::Value self_intersections_to_json(const SelfIntersections& s) {
  json::Value o = json::Value::object();
  o["crossing_face_pairs"] = static_cast<int>(s.pairs.size());
  o["folded_edges"] = s.folded_edges;
  o["faces"] = static_cast<int>(s.faces.size());
  o["truncated"] = s.truncated;
  return o;
}

}  // namespace crownlink
