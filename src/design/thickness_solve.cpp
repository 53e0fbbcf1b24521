// CrownLink's thickness loop: the abutment as the weighted erosion of the crown. See thickness_solve.h
// and docs/algorithms/lffd.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/geometry/ball_field.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/edge_geodesic.h>
#include <crownlink/geometry/membrane.h>
#include <crownlink/geometry/side_cache.h>
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/crossing_tracker.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <coroutine>
#include <cstdint>
#include <exception>
#include <iterator>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Twice the area-weighted normal of face t on positions x (unnormalized).
Vec3 face_normal(std::span<const Vec3> x, const Triangle& t) {
  return (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
}

/// `vertices` reordered so that vertices near each other in space (at `points`) follow each other: by the
/// Morton order of a 32 × 32 × 32 grid over their box, in index order within a cell (a counting sort).
/// Loops whose iterations do not depend on each other run in this order, so that consecutive iterations
/// read the same parts of the ball tree and of the crown's surface (a mesh's own vertex order may be
/// anything: a refined mesh appends its new vertices in the order the edges were split).
std::vector<int> spatial_order(std::span<const Vec3> points, const std::vector<int>& vertices) {
  constexpr int kBits = 5, kCells = 1 << kBits;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int v : vertices) {
    lo = lo.cwiseMin(points[v]);
    hi = hi.cwiseMax(points[v]);
  }
  const Vec3 scale = (hi - lo).cwiseMax(Vec3::Constant(1e-9)).cwiseInverse() * (kCells - 1e-6);
  std::vector<int> key(vertices.size()), start((size_t{1} << (3 * kBits)) + 1, 0);
  for (size_t k = 0; k < vertices.size(); ++k) {
    const Vec3 q = (points[vertices[k]] - lo).cwiseProduct(scale);
    int code = 0;
    for (int b = 0; b < kBits; ++b)
      for (int a = 0; a < 3; ++a) code |= ((static_cast<int>(q[a]) >> b) & 1) << (3 * b + a);
    key[k] = code;
    ++start[static_cast<size_t>(code) + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<int> order(vertices.size());
  for (size_t k = 0; k < vertices.size(); ++k)
    order[static_cast<size_t>(start[static_cast<size_t>(key[k])]++)] = vertices[k];
  return order;
}

/// A face is turned over when its abutment normal does not point to its crown normal's side.
bool turned_over(const Vec3& abutment_normal, const Vec3& crown_normal) {
  return !(abutment_normal.dot(crown_normal) > 0.0);
}

/// Edge-path distance from every vertex of region `to` to the nearest vertex of the other region, up to
/// `radius` (+inf beyond): sources are the other region's vertices next to region `to`.
std::vector<double> distance_to_other_region(const TriMesh& crown, const MeshTopology& topology,
                                             const RegionLabels& labels, Region to, double radius) {
  const int nv = static_cast<int>(crown.vertices.size());
  std::vector<std::pair<int, double>> sources;
  for (int v = 0; v < nv; ++v) {
    if (labels.region[v] == to) continue;
    for (int w : topology.neighbors(v))
      if (labels.region[w] == to) {
        sources.emplace_back(v, 0.0);
        break;
      }
  }
  std::vector<double> d(nv, std::numeric_limits<double>::infinity());
  if (sources.empty()) return d;
  EdgeGeodesic geodesic(crown, topology);
  for (const auto& [v, dist] : geodesic.ball(sources, radius))
    if (labels.region[v] == to) d[v] = dist;
  return d;
}

/// The state of one measurement: signed thickness per judged vertex and how it scores.
struct Score {
  int crossing = 0;  ///< abutment faces crossing other abutment faces
  int below = 0, above = 0;
  double rms = 0.0;
  /// Fewer vertices below range first (the hard bound), then fewer crossing faces (such an abutment
  /// cannot be milled), then fewer out of range, then the RMS error.
  [[nodiscard]] bool better_than(const Score& o) const {
    if (below != o.below) return below < o.below;
    if (crossing != o.crossing) return crossing < o.crossing;
    if (below + above != o.below + o.above) return below + above < o.below + o.above;
    return rms < o.rms;
  }
};

}  // namespace

std::vector<double> ramped_region_field(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                        double axial, double occlusal, double axial_edge, double occlusal_edge,
                                        double ramp) {
  const int nv = static_cast<int>(crown.vertices.size());
  if (labels.region.size() != crown.vertices.size())
    throw InputError("region field: the region labels do not match the crown's vertices");
  const double w = std::max(ramp, 1e-9);
  const std::vector<double> to_occlusal = distance_to_other_region(crown, topology, labels, Region::Axial, w);
  const std::vector<double> to_axial = distance_to_other_region(crown, topology, labels, Region::Occlusal, w);
  std::vector<double> f(nv);
  for (int v = 0; v < nv; ++v) {
    if (labels.region[v] == Region::Occlusal)
      f[v] = occlusal_edge + (occlusal - occlusal_edge) * std::min(1.0, to_axial[v] / w);
    else
      f[v] = axial_edge + (axial - axial_edge) * std::min(1.0, to_occlusal[v] / w);
  }
  return f;
}

namespace {
/// A clearance above a range's minimum, at most a quarter of the range.
double capped_clearance(double clearance, const ThicknessRange& r) {
  return std::clamp(clearance, 0.0, 0.25 * (r.hi - r.lo));
}
}  // namespace

std::vector<double> thickness_targets(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                      const ThicknessRanges& ranges, const ThicknessSolveOptions& options) {
  if (labels.region.size() != crown.vertices.size() || labels.in_margin_band.size() != crown.vertices.size())
    throw InputError("thickness targets: the region labels do not match the crown's vertices");
  ranges.validate();
  const ThicknessRange& ax = ranges.axial;
  const ThicknessRange& oc = ranges.occlusal;
  std::vector<double> t = ramped_region_field(
      crown, topology, labels, ax.lo + capped_clearance(options.clearance, ax),
      oc.lo + capped_clearance(options.clearance, oc), ax.lo + capped_clearance(options.boundary_clearance, ax),
      oc.lo + capped_clearance(options.boundary_clearance, oc), options.boundary_ramp);
  for (size_t v = 0; v < t.size(); ++v)
    if (topology.is_boundary_vertex(static_cast<int>(v)) || (labels.in_margin_band[v] && !options.margin_band_targets))
      t[v] = kNaN;
  return t;
}

double margin_line_depth(const ThicknessRanges& ranges, const ThicknessSolveOptions& options) {
  ranges.validate();
  return ranges.axial.lo + capped_clearance(options.clearance, ranges.axial);
}

namespace {

/// The coroutine a ThicknessSolve resumes: suspended at its start, at each pause and at its end. An
/// exception inside it is kept and rethrown by resume().
struct SolveTask {
  struct promise_type {
    std::exception_ptr error;
    SolveTask get_return_object() { return SolveTask{std::coroutine_handle<promise_type>::from_promise(*this)}; }
    std::suspend_always initial_suspend() noexcept { return {}; }
    std::suspend_always final_suspend() noexcept { return {}; }
    std::suspend_always yield_value(int) noexcept { return {}; }
    void return_void() noexcept {}
    void unhandled_exception() { error = std::current_exception(); }
  };
  std::coroutine_handle<promise_type> handle;

  SolveTask() = default;
  explicit SolveTask(std::coroutine_handle<promise_type> h) : handle(h) {}
  SolveTask(SolveTask&& o) noexcept : handle(std::exchange(o.handle, {})) {}
  SolveTask& operator=(SolveTask&& o) noexcept {
    if (this != &o) {
      if (handle) handle.destroy();
      handle = std::exchange(o.handle, {});
    }
    return *this;
  }
  SolveTask(const SolveTask&) = delete;
  SolveTask& operator=(const SolveTask&) = delete;
  ~SolveTask() {
    if (handle) handle.destroy();
  }
  void resume() {
    // Only after a run that threw (a finished solve is not resumed): its state is gone.
    if (handle.done()) throw SolveError("thickness solve: it stopped with an error and cannot go on; start it again");
    handle.resume();
    if (std::exception_ptr e = std::exchange(handle.promise().error, nullptr)) std::rethrow_exception(e);
  }
};

}  // namespace

/// What the solve's coroutine reads and writes; owned by ThicknessSolve, at a fixed address.
struct ThicknessSolve::State {
  const std::vector<Vec3>* crown = nullptr;
  std::vector<Vec3>* abutment = nullptr;
  ThicknessSolveInput in;
  int max_iterations = 0;
  ThicknessSolveOptions options;
  std::function<void(std::vector<Vec3>&)> clamp;
  int pause_at = 0;  ///< pause before the round with this index (rounds started, from 0)
  bool started = false, finished = false;
  ThicknessSolveResult result;
  SolveTask task;
};

namespace {

/// The balls whose union E the abutment stays outside of (BallField): crown vertex j's, of radius
/// t*_j, for every vertex with a target; the judged ones first (ball k < judged.size() is crown vertex
/// judged[k]'s), then the margin band's, whose targets only place the abutment there (the fixed margin
/// line may hold it thinner; the report judges the band apart); with a path of insertion, every ball's
/// shadow along it after them.
struct CrownBalls {
  std::vector<int> judged;
  std::vector<int> own_ball;  ///< per vertex: its own crown vertex's ball, -1 without a target
  std::vector<Vec3> centres;
  std::vector<double> radii;
};

CrownBalls crown_balls(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment, const ThicknessSolveInput& in,
                       const ThicknessSolveOptions& options) {
  const int nv = static_cast<int>(crown.size());
  CrownBalls b;
  b.own_ball.assign(nv, -1);
  auto in_band = [&](int j) { return !in.labels->in_margin_band.empty() && in.labels->in_margin_band[j]; };
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < nv; ++j)
      if (std::isfinite(in.targets[j]) && in_band(j) == (pass == 1)) {
        if (pass == 0) b.judged.push_back(j);
        b.own_ball[j] = static_cast<int>(b.centres.size());
        b.centres.push_back(crown[j]);
        b.radii.push_back(in.targets[j]);
      }
  if (options.seat_axis == Vec3::Zero()) return b;
  // The balls' shadows along the path of insertion (ThicknessSolveOptions::seat_axis), after every
  // vertex's own ball: the solve's loops index the judged ones first.
  const Vec3 a = options.seat_axis.normalized();
  const double grow = std::sin(options.seat_taper_deg * std::numbers::pi / 180.0);
  double top = -std::numeric_limits<double>::infinity();
  for (const Vec3& c : crown) top = std::max(top, c.dot(a));
  auto shadow = [&](const Vec3& at, double r, double from) {
    // A copy: `at` may be an element of `centres`, which grows below (a reference would dangle).
    const Vec3 c = at;  // NOLINT(performance-unnecessary-copy-initialization)
    const double step = std::max(0.1 * r, 0.02);
    for (double z = from; c.dot(a) + z - (r + z * grow) <= top; z += step) {
      b.centres.emplace_back(c + z * a);
      b.radii.push_back(r + z * grow);
    }
  };
  const size_t own = b.centres.size();
  for (size_t k = 0; k < own; ++k) shadow(b.centres[k], b.radii[k], std::max(0.1 * b.radii[k], 0.02));
  // The margin line is fixed and has no ball, so nothing else keeps the rows above it from leaning out
  // past it (the crown flares from its margin): each crown margin vertex casts a shadow as wide as its
  // abutment vertex lies inside it across the axis, so the abutment above stays over the margin line.
  for (int i = 0; i < nv; ++i) {
    if (in.fixed.empty() || !in.fixed[i]) continue;
    const Vec3 d = abutment[i] - crown[i];
    const double across = (d - d.dot(a) * a).norm() - 2.0 * std::max(options.tolerance, 1e-6);
    if (across > 0.0) shadow(crown[i], across, 0.0);
  }
  return b;
}

/// The crown's surface: the given one refitted to the crown (SideCache reads its positions), else `own`
/// built on it. The crown does not move during a solve.
const SurfaceDistance& crown_surface_of(const std::vector<Vec3>& crown, const ThicknessSolveInput& in,
                                        std::optional<SurfaceDistance>& own) {
  if (!in.crown_surface) return own.emplace(crown, *in.faces, *in.topology);
  in.crown_surface->refit(crown);
  return *in.crown_surface;
}

/// The solve's stages and the state they share (thickness_solve.h gives the method). solve_body() runs
/// them in order: place_on_rays() (with a membrane over what no ray placed), repair_crossings(),
/// relax(), untangle(), repair_crossings() again and clamp_and_repair(); then evaluate() and correction
/// rounds (round()) until every judged crown vertex is in range, the rounds stop paying, or the
/// iterations run out; conclude() writes the result. Every stage moves the free abutment vertices in
/// place (`abutment`, #V, mm); the crown does not move.
class ErosionSolve {
 public:
  /// `start`: when the solve began (the setup's lap starts there).
  ErosionSolve(ThicknessSolve::State& st, Clock::time_point start)
      : ErosionSolve(st, start, crown_balls(*st.crown, *st.abutment, st.in, st.options)) {}

  // The first placement.
  void place_on_rays();
  void repair_crossings(int rounds);
  void relax(int passes) { relax_list(free_in_space_, passes, false); }
  void untangle(int passes);
  void clamp_and_repair();

  // The correction rounds.
  void start_rounds();
  /// A judged crown vertex out of range, or a crossing face, in the state measured last.
  [[nodiscard]] bool anything_to_correct() const { return current_.crossing + current_.below + current_.above > 0; }
  bool round();
  void conclude();

  /// What the rounds read back, kept across a pause: conclude() changes it to show the state it would
  /// return, and resume() puts it back, so the rounds go on exactly as if they had not paused.
  struct Paused {
    std::vector<Vec3> abutment, inward;
    std::vector<double> thickness;
    std::vector<SurfaceHit> hits;
    std::uint64_t hits_generation = 0;
    std::vector<int> last_crossing;
    Score current;
    ThicknessSolveResult result;
  };
  [[nodiscard]] Paused paused() const {
    return {abutment_, inward_, thickness_, hits_, hits_generation_, last_crossing_, current_, result_};
  }
  void resume(const Paused& p);

  /// Adds the time since the last lap (since start_lap(), or since the solve was made) to that stage
  /// of the solve's time (ThicknessSolveResult::stages, which conclude() writes).
  void lap(double ErosionStageTimes::*stage) {
    const auto now = Clock::now();
    stages_.*stage += std::chrono::duration<double, std::milli>(now - lap_start_).count();
    lap_start_ = now;
  }
  void start_lap() { lap_start_ = Clock::now(); }

 private:
  ErosionSolve(ThicknessSolve::State& st, Clock::time_point start, CrownBalls&& balls);

  // ∂E and the crown.
  [[nodiscard]] double exit_from_ball(const Vec3& y, const Vec3& g, int k) const;
  bool to_boundary(const Vec3& x, const Vec3& g, double ahead, Vec3& out, int& hint, bool stop_at_medial = true,
                   std::optional<BallField::Nearest> start = std::nullopt) const;
  bool inside_crown(const Vec3& x, int i, int donor = -1) { return side_.inside(x, i, i, donor); }
  void place(int i, int donor);
  // Membranes, relaxation, untangling.
  void fill(const std::vector<int>& holes, bool along_membrane);
  void down_to_boundary(int i, bool along_membrane);
  void relax_one(int i, bool keep_in_e);
  void relax_list(const std::vector<int>& list, int passes, bool keep_in_e);
  void test_turned(int f) { turned_[f] = turned_over(face_normal(abutment_, (*in_.faces)[f]), crown_normal_[f]); }
  // Crossings.
  std::vector<int> crossing_faces() { return crossings_.update(abutment_).faces; }
  [[nodiscard]] std::vector<int> patch_around(const std::vector<int>& faces, int rings) const;
  void undo_new_crossings(const std::vector<Vec3>& before, const std::vector<int>& before_faces, bool unpin);
  // The rounds.
  Score evaluate();
  bool thicken_thin_vertices();
  bool snap_thick_vertices();

  const std::vector<Vec3>& crown_;
  std::vector<Vec3>& abutment_;
  const ThicknessSolveInput& in_;
  const ThicknessSolveOptions& options_;
  const std::function<void(std::vector<Vec3>&)>& clamp_;
  ThicknessSolveResult& result_;
  // The time so far, kept here (not in result_, which a pause puts back): conclude() writes it there.
  Clock::time_point lap_start_;
  ErosionStageTimes stages_;
  double thickness_ms_ = 0;
  const int nv_, nf_;
  const double tol_;
  // mm: well past any wall a ball of a clinical radius fits in.
  static constexpr double kReach = 4.0 * 2.0 + 2.0;

  std::optional<SurfaceDistance> own_crown_surface_;  // without ThicknessSolveInput::crown_surface
  const SurfaceDistance& crown_surface_;
  std::vector<int> free_vertices_;
  // The free vertices in space order, for the loops over them whose iterations are independent (the
  // placement, the relaxation and untangling, the re-projection): the same results in less time. The
  // lists the membranes average keep the index order (Gauss–Seidel depends on it).
  std::vector<int> free_in_space_;
  std::vector<int> judged_;  // ball k < #judged is crown vertex judged_[k]'s
  // Per abutment vertex, the ball its queries try first (BallField::nearest's hint): at first its own
  // crown vertex's ball, then the last ball found holding one of its points. Written only by the
  // iteration that handles the vertex.
  std::vector<int> ball_hint_;
  BallField phi_;
  Vec3 centre_ = Vec3::Zero();  // where rays that leave the crown too early go instead (ThicknessSolveInput::center)
  // Inside the crown: a ray through a wall thinner than 2 r reaches φ ≥ 0 only beyond the far side.
  // Answers are remembered per abutment vertex (geometry/side_cache.h): the relaxation moves a vertex
  // by hundredths of a mm 1-2 mm inside the crown, where most tests need no query. One thread per
  // vertex at a time in the loops below.
  SideCache side_;
  std::vector<Vec3> inward_;  // the direction each vertex was placed along
  std::vector<char> placed_;
  // The repair, untangling and hole lists hold a few hundred to a few thousand vertices at a few
  // microseconds each: handed out in chunks, so that they too run on every core.
  ChunkOptions vertex_chunks_;

  // The membranes' compact copy (fill()).
  std::vector<int> slot_of_;
  std::vector<Vec3> membrane_normal_;  // valid for the holes of the fill in progress
  std::vector<Vec3> fill_points_;
  std::vector<int> fill_first_, fill_neighbours_;
  // The faces of the abutment that cross other faces of it. Asked about 13 times per solve, mostly
  // after a repair moved a few hundred vertices or nothing: searched again only where it moved.
  CrossingTracker crossings_;
  // Vertices within two rings of a fixed one: a fold held by the margin line (a scan's jagged gum
  // line) cannot be undone by re-filling the free vertices next to it, and a membrane there cuts
  // into the balls of the crown vertices above it; the repair leaves them where their rays put them.
  std::vector<char> near_fixed_;
  std::vector<Vec3> next_;    // relax_list()'s pass, written before any vertex of the list moves
  std::vector<char> pinned_;  // placed at a crown vertex's nearest point of ∂E by a snap: stays
  std::vector<char> mark_;
  std::vector<int> tangled_;
  std::vector<Vec3> crown_normal_;  // per face, unnormalized
  std::vector<char> turned_;
  std::vector<Vec3> untangle_best_;  // the abutment at the pass with the fewest turned faces
  std::vector<char> keep_;           // vertices undo_new_crossings leaves where they are
  std::vector<Vec3> unclamped_;

  // The crown-side detection (evaluate()). The abutment surface is built once, at the first
  // evaluation, and refitted after every move; each query starts at the previous answer's face (a warm
  // start: the abutment moves little between rounds).
  std::vector<SurfaceHit> hits_;
  std::vector<double> thickness_;  // judged_[k]'s, mm
  std::vector<Vec3> judged_points_;
  std::optional<SurfaceDistance> own_surface_;
  SurfaceDistance* surface_ = nullptr;
  std::vector<int> warm_faces_;
  std::vector<int> last_crossing_;  // the crossing faces of the state evaluate() measured last
  // The surface's generation `hits_` belong to (0 = none yet): after a round that moved a few hundred
  // vertices, the next evaluation searches again only what those moves can have changed.
  std::uint64_t hits_generation_ = 0;

  // The rounds.
  Score current_, best_score_;
  std::vector<Vec3> best_;
  int since_best_ = 0;
  ThicknessBoundOptions snap_options_;
  std::vector<char> snapped_, refused_;
  std::vector<Vec3> before_snap_;
  std::vector<int> snap_;
  std::vector<Vec3> round_start_;
};

ErosionSolve::ErosionSolve(ThicknessSolve::State& st, Clock::time_point start, CrownBalls&& balls)
    : crown_(*st.crown),
      abutment_(*st.abutment),
      in_(st.in),
      options_(st.options),
      clamp_(st.clamp),
      result_(st.result),
      lap_start_(start),
      nv_(static_cast<int>(st.abutment->size())),
      nf_(static_cast<int>(st.in.faces->size())),
      tol_(std::max(st.options.tolerance, 1e-6)),
      crown_surface_(crown_surface_of(crown_, in_, own_crown_surface_)),
      judged_(std::move(balls.judged)),
      ball_hint_(std::move(balls.own_ball)),
      phi_(std::move(balls.centres), std::move(balls.radii)),
      side_(crown_surface_, nv_),
      inward_(nv_, Vec3::Zero()),
      placed_(nv_, 0),
      slot_of_(nv_, -1),
      membrane_normal_(nv_, Vec3::Zero()),
      crossings_(*in_.faces, nv_),
      near_fixed_(nv_, 0),
      next_(nv_),
      pinned_(nv_, 0),
      mark_(nv_, 0),
      crown_normal_(static_cast<size_t>(nf_)),
      turned_(static_cast<size_t>(nf_), 0),
      keep_(nv_, 0),
      snapped_(nv_, 0),
      refused_(nv_, 0),
      before_snap_(nv_) {
  for (int i = 0; i < nv_; ++i)
    if (in_.fixed.empty() || !in_.fixed[i]) free_vertices_.push_back(i);
  free_in_space_ = spatial_order(crown_, free_vertices_);
  if (in_.center)
    centre_ = *in_.center;
  else {
    for (const Vec3& c : crown_) centre_ += c;
    if (nv_ > 0) centre_ /= static_cast<double>(nv_);
  }
  vertex_chunks_.chunk = 64;
  vertex_chunks_.min_per_thread = 128;
  if (!in_.fixed.empty()) {
    for (int i = 0; i < nv_; ++i) near_fixed_[i] = in_.fixed[i];
    in_.topology->grow_by_rings(near_fixed_, 2);
  }
  for (int f = 0; f < nf_; ++f) crown_normal_[f] = face_normal(crown_, (*in_.faces)[f]);
  snap_options_.refine_levels = 5;  // from a good start (the current closest point): 0.4 rad down to 0.025
  snap_options_.initial_step = 0.4;
  snap_options_.rounds_per_level = 2;
}

// How far the ray y + t·g (t >= 0) stays inside ball k, which holds y: the larger root of
// |y + t·g − c_k|² = r_k², in the form without cancellation.
double ErosionSolve::exit_from_ball(const Vec3& y, const Vec3& g, int k) const {
  const Vec3 e = y - phi_.centre(k);
  const double a = g.squaredNorm(), b = e.dot(g), c = e.squaredNorm() - phi_.radius(k) * phi_.radius(k);
  if (!(c < 0.0) || !(a > 0.0)) return 0.0;  // y on the sphere (rounding) or no direction
  const double root = std::sqrt(b * b - a * c);
  return b > 0.0 ? -c / (b + root) : (root - b) / a;
}

// Along the ray x + h·g: x itself when it is in no ball, else the first h in (0, ahead] where φ
// turns non-negative. From each point inside the balls the ray goes on to just past where it leaves
// the deepest ball holding it: the segment lies inside that ball, so φ < 0 on it, and it is at least
// the sphere-tracing step −φ (the ball B(y, −φ) lies inside the deepest ball). Where it is outside
// every ball, that is the crossing, to `past`. (Sphere tracing and bisection stopped anywhere in a
// last bracket of tol, after about six queries on a molar; this takes about two.) After 32 balls it
// steps at least 4·tol and bisects back, so that a ray grazing ∂E ends too. False (out untouched)
// when there is no such h.
// `hint` (in/out): a ball tried first by each query (BallField::nearest), left at the last ball found
// holding a point of the ray; `start` = φ(x) when the caller knows it (the queries are most of the cost).
bool ErosionSolve::to_boundary(const Vec3& x, const Vec3& g, double ahead, Vec3& out, int& hint, bool stop_at_medial,
                               std::optional<BallField::Nearest> start) const {
  const BallField::Nearest at_x = start ? *start : phi_.nearest(x, 0.0, hint);
  if (at_x.phi >= 0) {
    out = x;
    return true;
  }
  hint = at_x.ball;
  // The ray must not pass the medial surface: once the ball that holds it deepest lies ahead of it
  // (the far side of a cusp or a thin wall), its own offset is behind it and it would land on the far
  // side's, folding the abutment.
  // Just past a sphere: far below tol, far above the rounding of x + h·g (coordinates of tens of mm).
  const double past = 1e-3 * tol_;
  double lo = 0.0, h = 0.0;  // φ < 0 on [0, lo)
  int deepest = at_x.ball;
  for (int balls = 1;; ++balls) {
    const double inside = exit_from_ball(x + h * g, g, deepest);
    lo = h + inside;
    h += std::max(inside + past, balls > 32 ? 4.0 * tol_ : 0.0);
    if (h > ahead) return false;
    const BallField::Nearest n = phi_.nearest(x + h * g, 0.0, hint);
    const Vec3 from_centre = x + h * g - n.centre;
    if (stop_at_medial && n.found && from_centre.dot(g) < -0.5 * from_centre.norm()) return false;
    if (n.phi >= 0) break;
    hint = deepest = n.ball;
  }
  double hi = h;  // φ >= 0 at hi
  while (hi - lo > tol_) {
    const double mid = 0.5 * (lo + hi);
    (phi_.inside(x + mid * g, hint) ? lo : hi) = mid;
  }
  out = x + hi * g;
  return true;
}

// Free abutment vertex i on ∂E: along its own ray from the crown, else toward the centre (unplaced when
// neither reaches ∂E inside the crown).
void ErosionSolve::place(int i, int donor) {
  const Vec3 own = -in_.rays[i];
  Vec3 x;
  const BallField::Nearest at_crown = phi_.nearest(crown_[i], 0.0, ball_hint_[i]);
  if (at_crown.phi >= 0) {  // next to the margin, outside every ball: the abutment meets the crown
    abutment_[i] = crown_[i];
    inward_[i] = own;
    placed_[i] = 1;
    return;
  }
  int& hint = ball_hint_[i];
  if (to_boundary(crown_[i], own, kReach, x, hint, true, at_crown) && inside_crown(x, i, donor)) {
    abutment_[i] = x;
    inward_[i] = own;
    placed_[i] = 1;
    return;
  }
  const Vec3 to_centre = centre_ - crown_[i];
  if (to_centre.norm() > 1e-9) {
    const Vec3 g = to_centre.normalized();
    hint = at_crown.ball;
    if (to_boundary(crown_[i], g, kReach, x, hint, true, at_crown) && inside_crown(x, i, donor)) {
      abutment_[i] = x;
      inward_[i] = g;
      placed_[i] = 1;
      return;
    }
  }
  placed_[i] = 0;
  inward_[i] = own;
}

// Every free abutment vertex on ∂E (place()), then a membrane over the vertices no ray placed.
void ErosionSolve::place_on_rays() {
  // In chunks, each on one thread: the vertex before in a chunk (a neighbour in space)
  // is the side test's donor, so most placements need no query of the crown (SideCache).
  parallel_chunks(static_cast<int>(free_in_space_.size()), [&](int begin, int end) {
    for (int k = begin; k < end; ++k) place(free_in_space_[k], k > begin ? free_in_space_[k - 1] : -1);
  });
  result_.projected += static_cast<int>(free_vertices_.size());
  std::vector<int> holes;
  for (int i : free_vertices_)
    if (!placed_[i]) holes.push_back(i);
  result_.unplaced = static_cast<int>(holes.size());
  if (!holes.empty()) fill(holes, false);
}

// Vertices no ray placed (under a cusp tip sharper than the balls, along a thin incisal edge) span a
// membrane between their placed neighbours (1-ring averaging), then go down to ∂E.
// The averaging runs on a compact copy: the holes' positions, then their neighbours outside them, with
// each hole's neighbours as indices into it (in the mesh's order, so the sums are the same). Hundreds of
// passes over a few thousand vertices then stay in cache (average_membrane).
void ErosionSolve::fill(const std::vector<int>& holes, bool along_membrane) {
  const int m = static_cast<int>(holes.size());
  fill_points_.clear();
  fill_first_.assign(1, 0);
  fill_neighbours_.clear();
  for (int k = 0; k < m; ++k) {
    slot_of_[holes[k]] = k;
    fill_points_.push_back(abutment_[holes[k]]);
  }
  for (int k = 0; k < m; ++k) {
    for (int w : in_.topology->neighbors(holes[k])) {
      if (slot_of_[w] < 0) {
        slot_of_[w] = static_cast<int>(fill_points_.size());
        fill_points_.push_back(abutment_[w]);
      }
      fill_neighbours_.push_back(slot_of_[w]);
    }
    fill_first_.push_back(static_cast<int>(fill_neighbours_.size()));
  }
  MembraneOptions membrane;
  membrane.max_passes = std::max(options_.fill_passes, 0);
  average_membrane(fill_points_, m, fill_first_, fill_neighbours_, membrane);
  for (int k = 0; k < m; ++k) {
    abutment_[holes[k]] = fill_points_[k];
    slot_of_[holes[k]] = -1;
    for (int w : in_.topology->neighbors(holes[k])) slot_of_[w] = -1;
  }
  // Down the membrane's own inward normal: neighbours go down nearly parallel, so the patch does not
  // fold again (rays toward one centre converge, and fold it where it is wide).
  // Only the holes' normals, each summed over its faces in the order vertex_normals() sums them (the
  // same values), all before any hole moves.
  if (along_membrane) {
    parallel_chunks(
        m,
        [&](int begin, int end) {
          for (int k = begin; k < end; ++k)
            membrane_normal_[holes[k]] = vertex_normal(abutment_, *in_.faces, *in_.topology, holes[k]);
        },
        vertex_chunks_);
  }
  parallel_chunks(
      m,
      [&](int begin, int end) {
        for (int k = begin; k < end; ++k) down_to_boundary(holes[k], along_membrane);
      },
      vertex_chunks_);
}

// A filled vertex i that lies in a ball goes down to ∂E: along the membrane's inward normal, else
// toward the centre, else by the nearest projection.
void ErosionSolve::down_to_boundary(int i, bool along_membrane) {
  int& hint = ball_hint_[i];
  if (!phi_.inside(abutment_[i], hint)) return;  // the membrane passes under the balls here already
  const int at_start = hint;
  Vec3 x;
  if (along_membrane && membrane_normal_[i].norm() > 0.5 &&
      to_boundary(abutment_[i], -membrane_normal_[i], kReach, x, hint, /*stop_at_medial=*/false) &&
      inside_crown(x, i)) {
    abutment_[i] = x;
    inward_[i] = -membrane_normal_[i];
    return;
  }
  // Inside a thin wall the balls of both sides overlap: go down the wall toward the centre, where
  // it thickens, to the first point clear of every ball.
  const Vec3 to_centre = centre_ - abutment_[i];
  hint = at_start;
  if (to_centre.norm() > 1e-9 &&
      to_boundary(abutment_[i], to_centre.normalized(), kReach, x, hint, /*stop_at_medial=*/false) &&
      inside_crown(x, i)) {
    abutment_[i] = x;
    inward_[i] = to_centre.normalized();
  } else if (phi_.project(x = abutment_[i], 0.5, tol_, &hint)) {
    abutment_[i] = x;
  }
}

// The free vertices of `faces` and of `rings` rings around them.
std::vector<int> ErosionSolve::patch_around(const std::vector<int>& faces, int rings) const {
  std::vector<char> in_patch(nv_, 0);
  for (int f : faces)
    for (int c = 0; c < 3; ++c) in_patch[(*in_.faces)[f][c]] = 1;
  in_.topology->grow_by_rings(in_patch, rings);
  std::vector<int> list;
  for (int i : free_vertices_)
    if (in_patch[i]) list.push_back(i);
  return list;
}

// Relaxation along ∂E: each free vertex moves toward its 1-ring centroid and back onto ∂E along its
// direction. Rays that converge under a ridge bunch their vertices and fold the mesh; this spreads
// them again without leaving ∂E (smoothing the abutment itself would cut into the balls).
void ErosionSolve::relax_one(int i, bool keep_in_e) {
  next_[i] = abutment_[i];
  if (pinned_[i]) return;  // placed at a crown vertex's nearest point of ∂E: stays
  const auto nb = in_.topology->neighbors(i);
  if (nb.empty()) return;
  Vec3 avg = Vec3::Zero();
  for (int w : nb) avg += abutment_[w];
  avg /= static_cast<double>(nb.size());
  Vec3 x = abutment_[i] + options_.relax_weight * (avg - abutment_[i]);
  // Untangling keeps a centroid that lies in E (no ball entered; deeper, so thicker, never
  // thinner); the plain relaxation puts every vertex back on ∂E.
  const bool kept_in_e = keep_in_e && !phi_.inside(x, ball_hint_[i]);
  if (kept_in_e || (phi_.project(x, 0.5, tol_, &ball_hint_[i]) && inside_crown(x, i))) next_[i] = x;
}

void ErosionSolve::relax_list(const std::vector<int>& list, int passes, bool keep_in_e) {
  for (int pass = 0; pass < passes; ++pass) {
    parallel_chunks(
        static_cast<int>(list.size()),
        [&](int begin, int end) {
          for (int k = begin; k < end; ++k) relax_one(list[k], keep_in_e);
        },
        vertex_chunks_);
    for (int i : list) abutment_[i] = next_[i];
    result_.projected += static_cast<int>(list.size());
  }
}

// Faces turned over against their crown face (rays that reach ∂E out of order): relax their
// vertices and 1-rings again until none is left, `untangle_passes` run out, or `untangle_patience`
// passes in a row did not turn fewer faces than the best pass; the abutment then returns to the best.
// A pass moves only the tangled vertices, so only their faces are tested again.
void ErosionSolve::untangle(int passes) {
  if (passes <= 0) return;
  for (int f = 0; f < nf_; ++f) test_turned(f);
  const bool keep_best = options_.untangle_patience > 0;  // else every pass is kept as it comes
  int best_turned = std::numeric_limits<int>::max(), since_best = 0, now_turned = 0;
  for (int pass = 0; pass < passes; ++pass) {
    std::fill(mark_.begin(), mark_.end(), 0);
    tangled_.clear();
    now_turned = 0;
    for (int f = 0; f < nf_; ++f) {
      if (!turned_[f]) continue;
      ++now_turned;
      const Triangle& t = (*in_.faces)[f];
      for (int c = 0; c < 3; ++c) {
        mark_[t[c]] = 1;
        for (int w : in_.topology->neighbors(t[c])) mark_[w] = 1;
      }
    }
    if (now_turned == 0) return;
    if (keep_best && now_turned < best_turned) {
      best_turned = now_turned;
      since_best = 0;
      untangle_best_ = abutment_;
    } else if (keep_best && ++since_best >= options_.untangle_patience) {
      break;
    }
    for (int i : free_in_space_)
      if (mark_[i]) tangled_.push_back(i);
    if (tangled_.empty()) break;  // every turned face has only fixed vertices
    relax_list(tangled_, 1, true);
    for (int i : tangled_)
      for (int f : in_.topology->vertex_faces(i)) test_turned(f);
    if (pass + 1 == passes) now_turned = static_cast<int>(std::count(turned_.begin(), turned_.end(), 1));
  }
  if (now_turned > best_turned) abutment_ = untangle_best_;
}

// Where the abutment passes through itself (rays from the two flanks of a cusp that crossed before
// reaching ∂E), the crossing faces and the rings around them are filled again from the vertices
// around them and sent down the membrane's normal to ∂E. A round that does not lower the number of
// crossing faces is taken back and the next one tries a patch a ring wider.
void ErosionSolve::repair_crossings(int rounds) {
  std::vector<int> faces = crossing_faces();
  for (int round = 0; round < rounds && !faces.empty(); ++round) {
    const std::vector<Vec3> before = abutment_, inward_before = inward_;
    std::vector<int> patch = patch_around(faces, 2 + round);
    std::erase_if(patch, [&](int i) { return near_fixed_[i] != 0; });
    fill(patch, true);
    relax_list(patch, options_.repair_relax_passes, /*keep_in_e=*/false);
    std::vector<int> after = crossing_faces();
    if (after.size() >= faces.size()) {
      abutment_ = before;
      inward_ = inward_before;
      // The membrane did not help (two sheets of ∂E close together under a fissure): relax the patch
      // along ∂E instead, keeping each centroid that lies in E.
      relax_list(patch, options_.repair_untangle_passes, /*keep_in_e=*/true);
      after = crossing_faces();
      if (after.size() >= faces.size()) {
        abutment_ = before;
        continue;
      }
    }
    result_.refilled += static_cast<int>(patch.size());
    faces = std::move(after);
  }
}

// Where the abutment crosses itself at more faces than `before_faces` (sorted), the patch around the
// faces that newly cross, a ring wider each pass, returns to `before`; after 5 passes everything does.
void ErosionSolve::undo_new_crossings(const std::vector<Vec3>& before, const std::vector<int>& before_faces,
                                      bool unpin) {
  for (int pass = 0; pass < 6; ++pass) {
    const std::vector<int> now = crossing_faces();
    std::vector<int> fresh;
    std::set_difference(now.begin(), now.end(), before_faces.begin(), before_faces.end(), std::back_inserter(fresh));
    // Only where the abutment crosses itself more than before: a fold held by the fixed margin
    // vertices shifts by a face or two from round to round, and undoing that would undo the round.
    if (fresh.empty() || now.size() <= before_faces.size()) return;
    if (pass == 5) {
      abutment_ = before;
      if (unpin) std::fill(pinned_.begin(), pinned_.end(), 0);
      return;
    }
    for (int i : patch_around(fresh, pass)) {
      if (keep_[i] && pass < 4) continue;
      abutment_[i] = before[i];
      if (unpin) pinned_[i] = 0;
    }
  }
}

// The reduction limit pushes vertices back one at a time onto an inward offset of the reference,
// which folds where that offset does (under a cusp narrower than the limit): where the limit makes
// the abutment cross itself, the vertices of the crossing faces keep their unlimited place, deeper
// than the limit but not folded.
void ErosionSolve::clamp_and_repair() {
  if (!clamp_) return;
  unclamped_ = abutment_;
  const std::vector<int> before = crossing_faces();
  clamp_(abutment_);
  undo_new_crossings(unclamped_, before, /*unpin=*/false);
}

// The judged crown vertices' exact thickness against the abutment as it is now, and its score.
Score ErosionSolve::evaluate() {
  const auto t1 = Clock::now();
  surface_->refit(abutment_);
  ClosestQuery query;
  query.hint_vertices = judged_;
  query.hint_faces = warm_faces_;  // -1: none yet (that query starts at its hint vertex's faces)
  query.nearest_vertex = false;
  if (!judged_.empty()) {
    if (hits_generation_ > 0)
      surface_->closest_all_since(judged_points_, hits_, hits_generation_, query);
    else
      surface_->closest_all(judged_points_, hits_, query);
  }
  hits_generation_ = surface_->generation();
  for (size_t k = 0; k < hits_.size(); ++k) warm_faces_[k] = hits_[k].face;
  Score sc;
  double sq = 0;
  for (size_t k = 0; k < judged_.size(); ++k) {
    const int j = judged_[k];
    // Unsigned: every vertex is placed inside the crown, and next to a fold held by the margin line
    // (a scan's jagged gum line) the open surface's pseudonormal tells the side wrongly; counting
    // those as too thin made the rounds trade them for real thin vertices.
    thickness_[k] = hits_[k].distance;
    const ThicknessRange& range = in_.ranges->of(in_.labels->region[j]);
    if (thickness_[k] < range.lo)
      ++sc.below;
    else if (thickness_[k] > range.hi)
      ++sc.above;
    const double e = thickness_[k] - in_.targets[j];
    sq += e * e;
  }
  sc.rms = judged_.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(judged_.size()));
  thickness_ms_ += ms_since(t1);
  last_crossing_ = crossing_faces();
  sc.crossing = static_cast<int>(last_crossing_.size());
  return sc;
}

// The first measurement, of the placed abutment: the rounds start from it.
void ErosionSolve::start_rounds() {
  hits_.resize(judged_.size());
  thickness_.resize(judged_.size());
  judged_points_.reserve(judged_.size());
  for (int j : judged_) judged_points_.push_back(crown_[j]);
  if (in_.abutment_surface)
    surface_ = in_.abutment_surface;
  else
    surface_ = &own_surface_.emplace(abutment_, *in_.faces, *in_.topology);
  warm_faces_.assign(judged_.size(), -1);
  if (!in_.warm_faces.empty())
    for (size_t k = 0; k < judged_.size(); ++k) {
      const int f = in_.warm_faces[static_cast<size_t>(judged_[k])];
      warm_faces_[k] = f >= 0 && f < nf_ ? f : -1;
    }
  current_ = evaluate();
  best_ = abutment_;
  best_score_ = current_;
}

// A crown vertex still thinner than its target (the abutment's triangles cut a chord into its ball, or
// a fixed vertex holds them there) gets a larger ball by the shortfall, and every free vertex goes back
// onto ∂E; one thin against a face a snap moved has that snap undone instead. False: none was thin.
bool ErosionSolve::thicken_thin_vertices() {
  bool changed = false;
  for (size_t k = 0; k < judged_.size(); ++k) {
    const ThicknessRange& range = in_.ranges->of(in_.labels->region[judged_[k]]);
    if (thickness_[k] >= range.lo) continue;
    // Thin against a face a snap moved: undo that snap first (the thin bound comes first).
    bool undone = false;
    for (int c = 0; c < 3; ++c) {
      const int v = (*in_.faces)[hits_[k].face][c];
      if (!pinned_[v]) continue;
      abutment_[v] = before_snap_[v];
      pinned_[v] = 0;
      refused_[v] = 1;
      undone = true;
    }
    if (undone) {
      changed = true;
      continue;
    }
    // Unsigned distance: a folded face can flip the sign.
    phi_.radius(static_cast<int>(k)) += std::max(in_.targets[judged_[k]] - hits_[k].distance, 0.0) + tol_;
    changed = true;
  }
  if (changed) {
    phi_.update_max();
    parallel_for(static_cast<int>(free_in_space_.size()), [&](int k) {
      const int i = free_in_space_[k];
      Vec3 x;
      if (phi_.project(x = abutment_[i], 0.5, tol_, &ball_hint_[i])) abutment_[i] = x;
    });
    result_.projected += static_cast<int>(free_vertices_.size());
  }
  return changed;
}

// A crown vertex too thick has its own abutment vertex where the rays and the relaxation put it; the
// nearest point of ∂E to it may be much nearer (a crease under a ridge the rays miss): the abutment
// vertex nearest to that point goes there (up to `snap_attempts` rounds per crown vertex). False: no
// crown vertex asked.
bool ErosionSolve::snap_thick_vertices() {
  snap_.clear();
  for (size_t k = 0; k < judged_.size(); ++k) {
    const int j = judged_[k];
    if (snapped_[j] >= options_.snap_attempts || (!in_.fixed.empty() && in_.fixed[j])) continue;
    if (thickness_[k] > in_.ranges->of(in_.labels->region[j]).hi) snap_.push_back(static_cast<int>(k));
  }
  std::vector<ClearPoint> targets_of(snap_.size());
  // Each search costs about half a millisecond: handed out a few at a time, so that a few hundred of
  // them keep every core busy (parallel_for's blocks start a thread per 2,048).
  ChunkOptions few_at_a_time;
  few_at_a_time.chunk = 4;
  few_at_a_time.min_per_thread = 8;
  parallel_chunks(
      static_cast<int>(snap_.size()),
      [&](int begin, int end) {
        for (int idx = begin; idx < end; ++idx) {
          const int k = snap_[idx];
          const int j = judged_[k];
          const Vec3 to_hit = hits_[k].point - crown_[j];
          const std::vector<Vec3> starts = {to_hit.norm() > 1e-9 ? Vec3(to_hit.normalized()) : Vec3(-in_.rays[j]),
                                            -in_.rays[j]};
          targets_of[idx] =
              nearest_clear_point(phi_, crown_surface_, crown_[j], j, -in_.rays[j], starts, snap_options_, &side_);
          ++snapped_[j];
        }
      },
      few_at_a_time);
  if (snap_.empty()) return false;
  // The abutment vertex nearest to that point moves there: its neighbours are on the same sheet of
  // the abutment, so its triangles stay short (moving crown vertex j's own vertex would stretch them
  // across the crease). The nearest claim wins where two crown vertices pick the same vertex.
  const PointIndex abutment_index(abutment_);
  std::vector<double> claim(nv_, std::numeric_limits<double>::infinity());
  std::vector<Vec3> claimed(nv_);
  std::vector<std::vector<size_t>> claims(nv_);  // the snaps that want each abutment vertex
  for (size_t idx = 0; idx < snap_.size(); ++idx) {
    const int k = snap_[idx];
    const ClearPoint& p = targets_of[idx];
    if (!(p.distance < hits_[k].distance - 0.005)) continue;
    const Neighbor n = abutment_index.nearest(p.point);
    if (n.index < 0 || (!in_.fixed.empty() && in_.fixed[n.index]) || refused_[n.index]) continue;
    claims[static_cast<size_t>(n.index)].push_back(idx);
    if (n.distance >= claim[n.index]) continue;
    claim[n.index] = n.distance;
    claimed[n.index] = p.point;
  }
  // Under a fissure every crown vertex around it wants the vertex at its bottom: of the points they
  // ask for, the vertex takes the one that leaves the worst of them least above its maximum.
  for (int i = 0; i < nv_; ++i) {
    const std::vector<size_t>& list = claims[static_cast<size_t>(i)];
    if (list.size() < 2 || !options_.snap_compromise) continue;
    double best_worst = std::numeric_limits<double>::infinity();
    for (const size_t a : list) {
      double worst = 0;
      for (const size_t b : list) {
        const int jb = judged_[static_cast<size_t>(snap_[b])];
        const double hi = in_.ranges->of(in_.labels->region[jb]).hi;
        worst = std::max(worst, (crown_[jb] - targets_of[a].point).norm() - hi);
      }
      if (worst < best_worst - 1e-12) {
        best_worst = worst;
        claimed[static_cast<size_t>(i)] = targets_of[a].point;
      }
    }
  }
  for (int i = 0; i < nv_; ++i) {
    if (!std::isfinite(claim[i])) continue;
    before_snap_[i] = abutment_[i];
    abutment_[i] = claimed[i];
    pinned_[i] = 1;
  }
  return true;
}

// One correction round: thin vertices get larger balls, thick ones snaps; then the untangling, the
// crossings the round made taken back, the reduction limit, and a measurement. False: the rounds stop
// (nothing was left to change, or `patience` rounds in a row found no better state).
bool ErosionSolve::round() {
  start_lap();
  round_start_ = abutment_;
  const std::vector<int> crossing_at_start = last_crossing_;  // evaluate() measured this state
  // The corners of the faces too close to a crown vertex are what this round must move: taking their
  // move back for a crossing would trade the hard lower bound for the crossing.
  std::fill(keep_.begin(), keep_.end(), 0);
  for (size_t k = 0; k < judged_.size(); ++k)
    if (thickness_[k] < in_.ranges->of(in_.labels->region[judged_[k]]).lo)
      for (int c = 0; c < 3; ++c) keep_[(*in_.faces)[hits_[k].face][c]] = 1;
  const bool thickened = thicken_thin_vertices();
  const bool snapped = snap_thick_vertices();
  if (!thickened && !snapped) {
    lap(&ErosionStageTimes::corrections_ms);
    return false;
  }
  untangle(options_.untangle_passes / 3);
  // A correction that makes the abutment cross itself (a snapped vertex pulling its faces through a
  // neighbouring sheet, a grown ball pushing a fold over) is taken back where it does: the vertices of
  // the newly crossing faces, a ring wider each pass, return to where the round found them.
  undo_new_crossings(round_start_, crossing_at_start, /*unpin=*/true);
  clamp_and_repair();
  lap(&ErosionStageTimes::corrections_ms);
  ++result_.iterations;
  current_ = evaluate();
  if (current_.better_than(best_score_)) {
    best_score_ = current_;
    best_ = abutment_;
    since_best_ = 0;
  } else if (++since_best_ >= options_.patience) {
    return false;
  }
  return true;
}

// Where the rounds end (or pause): the best state measured, repaired once more.
void ErosionSolve::conclude() {
  if (best_score_.better_than(current_)) {
    abutment_ = best_;
    current_ = best_score_;
  }
  // The rounds may leave folds the first repair had removed (a kept thin-fix, a snap): one more
  // repair of the state kept, taken only if it scores better.
  if (current_.crossing > 0 && options_.crossing_repair_rounds > 0) {
    const std::vector<Vec3> kept = abutment_;
    start_lap();
    repair_crossings(options_.crossing_repair_rounds);
    lap(&ErosionStageTimes::crossing_repair_ms);
    const Score repaired = evaluate();
    if (repaired.better_than(current_))
      current_ = repaired;
    else
      abutment_ = kept;
  }
  result_.crossings = crossings_.update(abutment_);  // mostly the evaluation's answer, reused
  assert(static_cast<int>(result_.crossings.faces.size()) == current_.crossing);
  result_.crossing_faces = current_.crossing;
  result_.below = current_.below;
  result_.above = current_.above;
  result_.all_in_range = current_.below + current_.above == 0;  // judged on thickness only
  result_.rms_error = current_.rms;
  if (result_.judged_vertices.size() != judged_.size()) result_.judged_vertices = judged_;
  result_.judged_hits = hits_;
  result_.hits_surface = in_.abutment_surface;  // null with a surface of its own, gone after the solve
  result_.hits_generation = hits_generation_;
  result_.thickness_ms = thickness_ms_;
  result_.stages = stages_;
  result_.solve_ms = stages_.sum();
}

void ErosionSolve::resume(const Paused& p) {
  if (in_.crown_surface) in_.crown_surface->refit(crown_);  // in case another solve refitted it meanwhile
  abutment_ = p.abutment;
  inward_ = p.inward;
  thickness_ = p.thickness;
  hits_ = p.hits;
  hits_generation_ = p.hits_generation;
  last_crossing_ = p.last_crossing;
  current_ = p.current;
  result_ = p.result;
}

SolveTask solve_body(ThicknessSolve::State& st) {
  ErosionSolve solve(st, Clock::now());
  solve.lap(&ErosionStageTimes::setup_ms);
  solve.place_on_rays();
  solve.lap(&ErosionStageTimes::placement_ms);
  solve.repair_crossings(st.options.crossing_repair_rounds);
  solve.lap(&ErosionStageTimes::crossing_repair_ms);
  solve.relax(st.options.relax_passes);
  solve.untangle(st.options.untangle_passes);
  solve.lap(&ErosionStageTimes::relaxation_ms);
  solve.repair_crossings(st.options.crossing_repair_rounds);
  solve.clamp_and_repair();
  solve.lap(&ErosionStageTimes::crossing_repair_ms);

  solve.start_rounds();
  for (int it = 0; it < st.max_iterations && solve.anything_to_correct(); ++it) {
    if (it >= st.pause_at) {
      // Paused: the caller sees what the solve would return if it ended here.
      const ErosionSolve::Paused work = solve.paused();
      solve.conclude();
      co_yield 0;
      solve.resume(work);
    }
    if (!solve.round()) break;
  }
  solve.conclude();
  st.finished = true;
}

}  // namespace

ThicknessSolve::ThicknessSolve(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                               const ThicknessSolveInput& in, int max_iterations, const ThicknessSolveOptions& options,
                               std::function<void(std::vector<Vec3>&)> clamp)
    : state_(std::make_unique<State>()) {
  const int nv = static_cast<int>(abutment.size());
  if (!in.topology || !in.faces || !in.labels || !in.ranges || static_cast<int>(crown.size()) != nv ||
      static_cast<int>(in.rays.size()) != nv || static_cast<int>(in.targets.size()) != nv ||
      (!in.fixed.empty() && static_cast<int>(in.fixed.size()) != nv) ||
      static_cast<int>(in.labels->region.size()) != nv)
    throw InputError("thickness solve: crown, abutment, rays, targets and labels must all have one entry per vertex");
  if (!in.warm_faces.empty() && static_cast<int>(in.warm_faces.size()) != nv)
    throw InputError("thickness solve: " + std::to_string(in.warm_faces.size()) + " warm-start faces for " +
                     std::to_string(nv) + " crown vertices");
  if (in.abutment_surface &&
      (in.abutment_surface->num_vertices() != nv || in.abutment_surface->faces().size() != in.faces->size()))
    throw InputError("thickness solve: the abutment surface given is not on the abutment's connectivity");
  if (in.crown_surface &&
      (in.crown_surface->num_vertices() != nv || in.crown_surface->faces().size() != in.faces->size()))
    throw InputError("thickness solve: the crown surface given is not on the crown's connectivity");
  State& st = *state_;
  st.crown = &crown;
  st.abutment = &abutment;
  st.in = in;
  st.max_iterations = max_iterations;
  st.options = options;
  st.clamp = std::move(clamp);
  st.task = solve_body(st);  // suspended before its first line
}

ThicknessSolve::~ThicknessSolve() = default;
ThicknessSolve::ThicknessSolve(ThicknessSolve&&) noexcept = default;
ThicknessSolve& ThicknessSolve::operator=(ThicknessSolve&&) noexcept = default;

bool ThicknessSolve::run(int rounds) {
  State& st = *state_;
  if (st.finished) return true;
  if (rounds <= 0 && st.started) return false;  // paused before a round: resuming would start it
  st.started = true;
  const long long until = static_cast<long long>(st.pause_at) + std::max(rounds, 0);
  st.pause_at = static_cast<int>(std::min<long long>(until, std::numeric_limits<int>::max()));
  st.task.resume();
  return st.finished;
}

bool ThicknessSolve::finished() const {
  return state_->finished;
}
const ThicknessSolveResult& ThicknessSolve::result() const {
  return state_->result;
}

int count_turned_faces(std::span<const Vec3> crown, std::span<const Vec3> abutment, std::span<const Triangle> faces) {
  if (crown.size() != abutment.size())
    throw InputError("count_turned_faces: " + std::to_string(crown.size()) + " crown and " +
                     std::to_string(abutment.size()) + " abutment vertices");
  int n = 0;
  for (const Triangle& t : faces) {
    for (int c = 0; c < 3; ++c)
      if (t[c] < 0 || static_cast<size_t>(t[c]) >= crown.size())
        throw InputError("count_turned_faces: face vertex " + std::to_string(t[c]) + " out of range");
    n += turned_over(face_normal(abutment, t), face_normal(crown, t)) ? 1 : 0;
  }
  return n;
}

ThicknessSolveResult solve_thickness(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                                     const ThicknessSolveInput& input, int max_iterations,
                                     const ThicknessSolveOptions& options,
                                     const std::function<void(std::vector<Vec3>&)>& clamp) {
  ThicknessSolve solve(crown, abutment, input, max_iterations, options, clamp);
  solve.run(std::numeric_limits<int>::max());
  return solve.result();
}

}  // namespace crownlink
