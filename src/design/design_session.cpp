#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/deform/dmffd.h>
#include <crownlink/design/design_session.h>
#include <crownlink/design/initial_abutment.h>
#include <crownlink/design/linkage.h>
#include <crownlink/design/solids.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/design/thickness_loop.h>
#include <crownlink/frame/auto_landmarks.h>
#include <crownlink/frame/classification.h>
#include <crownlink/frame/landmarks.h>
#include <crownlink/frame/sef.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/geometry/curvature.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/geometry/offset.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/plausibility.h>
#include <crownlink/mesh/self_intersection.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

int landmark_index(char id) {
  if (id < 'A' || id > 'D') throw InputError(std::string("unknown landmark '") + id + "' (use A, B, C or D)");
  return id - 'A';
}

std::string mm(double v, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

/// A crown thickness field with the positions it was measured at, as a 64-bit key (positions_key).
struct MeasuredThickness {
  std::uint64_t key = 0;
  ThicknessField field;
};

/// A key of the crown's and the abutment's positions, bit for bit (a word-wise mix; 2.3 ms at 250k
/// vertices): a field measured at positions with the same key is the field measuring them again gives.
std::uint64_t positions_key(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment) {
  std::uint64_t h = 0x9E3779B97F4A7C15ull ^ (crown.size() * 0x100000001B3ull) ^ abutment.size();
  for (const std::vector<Vec3>* points : {&crown, &abutment})
    for (const Vec3& x : *points)
      for (int k = 0; k < 3; ++k) {
        std::uint64_t w = 0;
        std::memcpy(&w, &x[k], sizeof w);
        h = (h ^ w) * 0xFF51AFD7ED558CCDull;
        h ^= h >> 32;
      }
  return h;
}

/// The undoable document: everything a design is, and nothing derived but the thickness it measured
/// (a cache: it equals measuring the document's crown against its abutment).
struct Document {
  std::string description;
  std::array<std::optional<LandmarkPick>, 4> landmarks;
  std::vector<std::string> landmark_notes;
  bool flip_z = false;  // the user reversed the frame's Z (flip_frame_z)
  DesignParams params;
  bool has_abutment = false;
  std::vector<Vec3> crown, abutment, abutment_reference;  // #V each (abutment ones when has_abutment)
  std::vector<Vec3> crown_lattice, abutment_lattice;      // control points P (world mm)
  // The crown's thickness at this step (when it had an abutment), so that undo and redo need not measure
  // it again; shared between the copies of the step. Not saved: a reopened session measures it.
  std::shared_ptr<const MeasuredThickness> thickness;

  [[nodiscard]] size_t bytes() const {
    const size_t field =
        thickness ? thickness->field.value.size() * (sizeof(double) + sizeof(Vec3) + sizeof(int) + 1) : 0;
    return sizeof(Vec3) * (crown.size() + abutment.size() + abutment_reference.size() + crown_lattice.size() +
                           abutment_lattice.size()) +
           field;
  }
};

/// A brush drags hundreds of nearly coincident handles: their Gram matrix is badly conditioned, and
/// keeping eigenvalues down to 1e-12 of the largest (the library default) lets the minimum-norm solution
/// move far control points by metres. Dropping those below 1e-6 (singular values below 1e-3) keeps the
/// handles within a micrometre of their targets and the rest of the tooth in place.
DmffdOptions drag_solve_options() {
  DmffdOptions o;
  o.regularization = 1e-6;
  return o;
}

constexpr size_t kMaxBrushHandles = 24;

constexpr size_t kHistoryBudgetBytes = size_t{512} << 20;
constexpr size_t kHistoryMaxSteps = 200;

json::Value positions_to_json(const std::vector<Vec3>& p) {
  json::Value::Array a;
  a.reserve(p.size() * 3);
  for (const Vec3& v : p) {
    a.emplace_back(v.x());
    a.emplace_back(v.y());
    a.emplace_back(v.z());
  }
  return json::Value(std::move(a));
}

std::vector<Vec3> positions_from_json(const json::Value& v, const std::string& what, size_t expected) {
  const auto& a = v.as_array(what);
  if (a.size() != expected * 3)
    throw InputError(what + " has " + std::to_string(a.size()) + " numbers, expected " + std::to_string(expected * 3));
  std::vector<Vec3> p(expected);
  for (size_t i = 0; i < expected; ++i)
    p[i] = Vec3(a[3 * i].as_number(what), a[3 * i + 1].as_number(what), a[3 * i + 2].as_number(what));
  return p;
}

}  // namespace

struct DesignSession::Impl {
  // ---- the tooth (fixed for a design) ----
  TriMesh tooth;
  std::string name, path;
  std::vector<std::string> load_warnings;
  MeshTopology topology;
  std::vector<int> margin;       // the margin loop (longest boundary loop), may be empty
  std::vector<char> fixed;       // abutment vertices that never move: the margin loop
  std::vector<Vec3> directions;  // #V: the smoothed normal field of the tooth, along which the loop moves the abutment
  std::optional<GaussianCurvature> curvature;

  // ---- the document and its history ----
  Document doc;
  std::vector<Document> history;  // history[position - 1] is the current document
  int position = 0;
  long long revision = 0, saved_revision = 0;
  long long thickness_serial = 0;  // changes with every new thickness field (forced_cache's key)
  mutable std::optional<ForcedTooThick> forced_cache;
  mutable long long forced_serial = -1;
  // The export meshes of the current crown and abutment (each a crossing search or more to build): an
  // export and its report ask for them several times. Keyed by the document revision and the thickness
  // serial, one of which changes whenever the crown, the abutment or the parameters do.
  struct ExportMeshes {
    long long revision = -1, serial = -1;
    std::optional<TriMesh> closed_abutment, inner_crown, crown_solid;
    // find_self_intersections() of each, from the search that built it (none for an abutment without margin)
    std::optional<SelfIntersections> closed_abutment_crossings, inner_crown_crossings, crown_solid_crossings;
  };
  mutable ExportMeshes export_cache;
  ExportMeshes& export_meshes_of_now() const {
    if (export_cache.revision != revision || export_cache.serial != thickness_serial) {
      export_cache = ExportMeshes{};
      export_cache.revision = revision;
      export_cache.serial = thickness_serial;
    }
    return export_cache;
  }

  // ---- derived from the document ----
  bool frame_valid = false;
  ToothFrame tooth_frame;
  RegionLabels labels;
  std::vector<std::string> frame_notes;
  TriMesh crown, abutment;
  std::unique_ptr<Dmffd> crown_dmffd, abutment_dmffd, local_dmffd;
  std::vector<Vec3> reference_normals;
  AbutmentScale scale;
  ThicknessField thickness;
  std::uint64_t thickness_key = 0;  // positions_key of the crown and abutment `thickness` was measured at
  // The crown's thickness meter on the tooth's connectivity (made with the first abutment): the loop's
  // solves refit its abutment surface and measure_crown_thickness() warm-starts from its last faces.
  std::unique_ptr<CrownThicknessMeter> meter;
  // The crown's surface on the same connectivity, refitted by each solve instead of built.
  std::unique_ptr<SurfaceDistance> crown_surface;
  // The abutment's self-intersections as the last thickness solve left them, and the positions they
  // belong to: crossing_warning() searches the whole mesh only when the abutment is elsewhere.
  std::vector<Vec3> solved_positions;
  SelfIntersections solved_crossings;

  StageTimings timings;
  std::vector<std::string> warnings, all_warnings;

  // ---- the drag in progress ----
  struct Drag {
    bool active = false;
    int vertex = -1;
    double radius = 0;
    std::vector<int> handles;
    std::vector<double> weights;
    Vec3 applied_crown = Vec3::Zero(), applied_abutment = Vec3::Zero();
    double t_Q = 0;
    Vec3 n_Q = Vec3::UnitZ();
    Region region = Region::Axial;
    LinkageResult last;
    double needed_depth = 0;  // mm: how far the linkage wanted q inside the reference abutment (before the limit)
    /// The last update() ran the loop on the crown as it is now and the loop ended within the live
    /// iterations (converged, or no round could improve): finish() keeps this abutment.
    bool solved = false;
    /// The last update()'s loop when it paused at its live cap (not solved): finish() runs the same
    /// loop on to its end instead of starting again, so a long solve is not paid twice and the result
    /// is the one a scripted edit's loop gives from the same start.
    std::unique_ptr<ThicknessLoop> paused;
    std::vector<Vec3> scratch;
  } drag;

  // -------------------------------------------------------------------------------------------------------
  void require_tooth() const {
    if (tooth.empty()) throw InputError("no tooth loaded: open a tooth first (STL, PLY or OBJ)");
  }
  void require_frame() const {
    require_tooth();
    if (!frame_valid) throw InputError("the frame needs all four landmarks A, B, C, D: pick them or use Auto");
  }
  void require_abutment() const {
    require_frame();
    if (!doc.has_abutment) throw InputError("no abutment yet: generate the abutment first");
  }

  const GaussianCurvature& gaussian() {
    if (!curvature) curvature = gaussian_curvature(tooth, topology);
    return *curvature;
  }

  LoopContext loop_context() const {
    LoopContext c;
    c.topology = &topology;
    c.faces = &tooth.faces;
    c.labels = &labels;
    c.params = &doc.params;
    c.fixed = fixed;
    c.reference = doc.abutment_reference;
    c.reference_normals = reference_normals;
    c.origin = tooth_frame.frame.origin;
    c.directions = directions;
    if (doc.params.path_of_insertion) {
      c.solve_options.seat_axis = tooth_frame.frame.z;
      c.solve_options.seat_taper_deg = doc.params.insertion_taper;
    }
    c.meter = meter.get();
    c.crown_surface = crown_surface.get();
    return c;
  }

  void start_tooth(TriMesh mesh, std::string tooth_name, std::string tooth_path, std::vector<std::string> warns) {
    MeshTopology topo(mesh);
    tooth = std::move(mesh);
    topology = std::move(topo);
    name = std::move(tooth_name);
    path = std::move(tooth_path);
    load_warnings = std::move(warns);
    margin = topology.boundary_loops().empty() ? std::vector<int>{} : topology.boundary_loops().front();
    fixed.assign(tooth.vertices.size(), 0);
    for (int v : margin) fixed[v] = 1;
    directions = smoothed_normal_field(tooth, topology);
    curvature.reset();
    drag = Drag{};  // a paused loop points into the meter
    meter.reset();  // a new connectivity
    crown_surface.reset();
    solved_positions.clear();
    Document d;
    d.description = "load " + name;
    d.crown = tooth.vertices;
    history.clear();
    position = 0;
    all_warnings = load_warnings;
    warnings = load_warnings;
    commit(std::move(d));
    rebuild_derived();  // crown() is the tooth until the first edit
    saved_revision = revision;
  }

  /// Makes `d` the current document, as a new history step.
  void commit(Document d) {
    // The field measured last goes with the step when it belongs to the step's positions.
    d.thickness.reset();
    if (d.has_abutment && !thickness.value.empty() && positions_key(d.crown, d.abutment) == thickness_key)
      d.thickness = std::make_shared<const MeasuredThickness>(MeasuredThickness{thickness_key, thickness});
    history.resize(position);
    history.push_back(d);
    position = static_cast<int>(history.size());
    // Bounded memory: drop the oldest steps beyond the budget (the first, the load, is kept).
    size_t total = 0;
    for (const Document& h : history) total += h.bytes();
    while (history.size() > 2 && (total > kHistoryBudgetBytes || history.size() > kHistoryMaxSteps)) {
      total -= history[1].bytes();
      history.erase(history.begin() + 1);
      --position;
    }
    doc = std::move(d);
    ++revision;
  }

  /// Rebuilds everything derived from `doc` (after undo, redo, load).
  void rebuild_derived() {
    frame_valid = false;
    frame_notes = doc.landmark_notes;
    labels = {};
    crown = TriMesh{doc.crown, tooth.faces};
    abutment = {};
    crown_dmffd.reset();
    abutment_dmffd.reset();
    local_dmffd.reset();
    thickness = {};
    thickness_key = 0;
    ++thickness_serial;
    if (!std::all_of(doc.landmarks.begin(), doc.landmarks.end(), [](const auto& l) { return l.has_value(); })) return;
    Landmarks pts;
    for (int i = 0; i < 4; ++i) pts[i] = doc.landmarks[i]->point;
    FrameOptions fo;
    fo.flip_z = doc.flip_z;
    tooth_frame = build_frame(tooth, topology, pts, fo);
    labels = classify_regions(tooth, topology, tooth_frame.frame, tooth_frame.box, classify_options(doc.params));
    // The abutment's shoulder (the margin band) keeps its initial shape: moving it next to the fixed
    // margin line folds triangles.
    fixed.assign(tooth.vertices.size(), 0);
    for (size_t v = 0; v < fixed.size(); ++v) fixed[v] = labels.in_margin_band[v];
    for (int v : margin) fixed[v] = 1;
    frame_valid = true;
    if (!tooth_frame.z_reason.empty()) frame_notes.push_back(tooth_frame.z_reason);

    LatticeOptions lo;
    lo.cells = doc.params.crown_lattice;
    BernsteinLattice crown_lattice(tooth_frame.frame, tooth_frame.box, lo);
    crown_dmffd = std::make_unique<Dmffd>(std::move(crown_lattice), tooth.vertices, drag_solve_options());
    if (!doc.crown_lattice.empty()) crown_dmffd->lattice().set_control_points(doc.crown_lattice);
    if (!doc.has_abutment) return;

    abutment = TriMesh{doc.abutment, tooth.faces};
    scale = abutment_scale(tooth_frame.box, doc.params.d_axial, doc.params.d_occlusion, doc.params.initial_scaling);
    const TriMesh reference{doc.abutment_reference, tooth.faces};
    reference_normals = vertex_normals(reference);
    const LocalBox abox = local_bounding_box(reference, tooth_frame.frame);
    BernsteinLattice abutment_lattice(tooth_frame.frame, abox, lo);
    abutment_dmffd = std::make_unique<Dmffd>(std::move(abutment_lattice), doc.abutment_reference, drag_solve_options());
    if (!doc.abutment_lattice.empty()) abutment_dmffd->lattice().set_control_points(doc.abutment_lattice);
    LatticeOptions local;
    local.cells = doc.params.local_lattice;
    local_dmffd = std::make_unique<Dmffd>(BernsteinLattice(tooth_frame.frame, abox, local), doc.abutment_reference,
                                          drag_solve_options());
    if (!meter) {
      meter = std::make_unique<CrownThicknessMeter>(abutment.vertices, tooth.faces, topology);
      crown_surface = std::make_unique<SurfaceDistance>(crown.vertices, tooth.faces, topology);
    }
    thickness_key = positions_key(crown.vertices, abutment.vertices);
    if (doc.thickness && doc.thickness->key == thickness_key)
      thickness = doc.thickness->field;  // undo, redo: the step's own field
    else
      thickness = measure_crown_thickness(crown.vertices, abutment.vertices, loop_context());
    ++thickness_serial;
  }

  /// Commits a document whose landmarks changed. A new frame invalidates the design built on the old
  /// one; if the new landmarks give no valid frame, the session stays as it was.
  void commit_landmarks(Document d, std::vector<std::string> notes) {
    d.has_abutment = false;
    d.crown = tooth.vertices;
    d.crown_lattice.clear();
    d.abutment.clear();
    d.abutment_reference.clear();
    d.abutment_lattice.clear();
    Document previous = std::move(doc);
    doc = std::move(d);
    try {
      rebuild_derived();
    } catch (...) {
      doc = std::move(previous);
      rebuild_derived();
      throw;
    }
    // What was just built from the new document stays: nothing derived refers into `doc` (it is copied
    // from), so it is the same when the document moves into the history.
    Document committed = std::move(doc);
    doc = std::move(previous);
    commit(std::move(committed));
    set_warnings(std::move(notes));
  }

  void set_warnings(std::vector<std::string> w) {
    warnings = std::move(w);
    all_warnings.insert(all_warnings.end(), warnings.begin(), warnings.end());
  }

  /// Copies the derived state back into the document (after drags and loops).
  void sync_document() {
    doc.crown = crown.vertices;
    if (crown_dmffd) doc.crown_lattice = crown_dmffd->lattice().control_points();
    if (doc.has_abutment) {
      doc.abutment = abutment.vertices;
      doc.abutment_lattice = abutment_dmffd->lattice().control_points();
    }
  }

  void generate() {
    require_frame();
    const auto t0 = Clock::now();
    Document d = doc;
    const std::vector<std::string> inert = params_without_effect(d.params);
    if (std::find(inert.begin(), inert.end(), "d_axial") != inert.end())  // the ranges shape it, not D
      d.description = "generate abutment (axial " + mm(d.params.ranges.axial.lo) + "-" + mm(d.params.ranges.axial.hi) +
                      " mm, occlusal " + mm(d.params.ranges.occlusal.lo) + "-" + mm(d.params.ranges.occlusal.hi) +
                      " mm)";
    else
      d.description = "generate abutment (D_axial " + mm(d.params.d_axial) + ", D_occlusion " +
                      mm(d.params.d_occlusion) + ", " + std::to_string(d.params.abutment_smoothing_iterations) +
                      " smoothing passes)";
    const TriMesh current_crown{d.crown, tooth.faces};
    const TriMesh initial = initial_abutment(current_crown, topology, tooth_frame.frame, tooth_frame.box, d.params);
    d.has_abutment = true;
    d.abutment = initial.vertices;
    d.abutment_reference = initial.vertices;
    d.abutment_lattice.clear();
    Document previous = std::move(doc);
    doc = std::move(d);
    try {
      rebuild_derived();
      // Bring the initial abutment into range (no reduction limit for the abutment's own generation).
      DesignParams loop_params = doc.params;
      loop_params.max_abutment_reduction = 5.0;
      LoopContext c = loop_context();
      c.params = &loop_params;
      const LoopResult r = run_thickness_loop(crown.vertices, abutment.vertices, *local_dmffd, c,
                                              std::max(doc.params.max_iterations, 60));
      doc.abutment = abutment.vertices;
      doc.abutment_reference = abutment.vertices;  // the linkage limit counts from here
      rebuild_derived();
      timings = {};
      timings.thickness_ms = r.thickness_ms;
      timings.dmffd_abutment_ms = r.dmffd_ms;
      timings.erosion = r.erosion;
      timings.smoothing_ms = r.smoothing_ms;
      timings.iterations = r.iterations;
      timings.total_ms = ms_since(t0);
      timings.converged = thickness_report().all_in_range;
      std::vector<std::string> w;
      if (std::string p = params_without_effect_warning(doc.params); !p.empty()) w.push_back(std::move(p));
      if (!timings.converged) w.push_back(out_of_range_warning("the initial abutment"));
      if (auto c = crossing_warning("the initial abutment")) w.push_back(*c);
      set_warnings(std::move(w));
    } catch (...) {
      doc = std::move(previous);
      rebuild_derived();
      throw;
    }
    Document committed = doc;
    doc = std::move(previous);
    commit(std::move(committed));
  }

  ThicknessReport thickness_report() const {
    if (!doc.has_abutment) return {};
    return summarize(thickness, labels, doc.params.ranges);
  }

  ForcedTooThick forced() const {
    if (!doc.has_abutment) return {};
    if (forced_cache && forced_serial == thickness_serial) return *forced_cache;
    std::vector<Vec3> inward(directions.size());
    for (size_t i = 0; i < directions.size(); ++i) inward[i] = -directions[i];
    ThicknessBoundOptions bound;
    bound.columns_axis = tooth_frame.frame.z;
    if (doc.params.path_of_insertion) {  // what a seatable abutment could reach
      bound.seat_axis = tooth_frame.frame.z;
      bound.seat_taper_deg = doc.params.insertion_taper;
    }
    forced_cache = crownlink::forced_too_thick(crown, topology, labels, doc.params.ranges, thickness, inward, bound);
    forced_serial = thickness_serial;
    return *forced_cache;
  }
  std::optional<ForcedTooThick> forced_if_known() const {
    if (!doc.has_abutment || !forced_cache || forced_serial != thickness_serial) return std::nullopt;
    return forced_cache;
  }

  /// A warning when the abutment passes through itself (it could not be milled), else nothing.
  std::optional<std::string> crossing_warning(const std::string& what) const {
    const bool solved =
        solved_positions.size() == abutment.vertices.size() &&
        std::memcmp(solved_positions.data(), abutment.vertices.data(), sizeof(Vec3) * solved_positions.size()) == 0;
    const SelfIntersections c = solved ? solved_crossings : find_self_intersections(abutment);
    if (c.none()) return std::nullopt;
    std::ostringstream s;
    s << what << ": the abutment passes through itself at " << c.faces.size() << " faces (" << c.pairs.size()
      << " crossing face pairs): it cannot be milled as it is; undo the last edit or "
      << "regenerate the abutment";
    return s.str();
  }

  std::string out_of_range_warning(const std::string& what) const {
    const ThicknessReport r = thickness_report();
    std::ostringstream s;
    s << what << ": thickness still out of range after " << timings.iterations
      << (timings.iterations == 1 ? " iteration" : " iterations") << " (axial " << r.axial.below << " too thin, "
      << r.axial.above << " too thick; occlusal " << r.occlusal.below << " too thin, " << r.occlusal.above
      << " too thick; min axial " << mm(r.axial.min) << " mm, min occlusal " << mm(r.occlusal.min) << " mm)";
    return s.str();
  }

  // ---- drags -------------------------------------------------------------------------------------------
  void begin(int vertex, double radius) {
    require_abutment();
    if (drag.active) throw InputError("a drag is already in progress: end or cancel it first");
    if (vertex < 0 || vertex >= crown.num_vertices())
      throw InputError("crown vertex " + std::to_string(vertex) + " does not exist");
    if (!std::isfinite(radius) || radius < 0 || radius > 10)
      throw InputError("brush radius must be between 0 and 10 mm, not " + mm(radius));
    drag = {};
    drag.active = true;
    drag.vertex = vertex;
    drag.radius = radius;
    const Vec3 centre = crown.vertices[vertex];
    if (radius > 0) {
      std::vector<std::pair<double, int>> inside;
      for (int i = 0; i < crown.num_vertices(); ++i) {
        const double r = (crown.vertices[i] - centre).norm();
        if (r < radius) inside.emplace_back(r, i);
      }
      std::sort(inside.begin(), inside.end());
      // Handles no closer to each other than the lattice can tell apart (two cells): the narrowest
      // deformation a Bernstein lattice makes is one handle's kernel, several mm wide, so nearly
      // coincident handles with different targets make the least-squares drag oscillate (measured: a
      // 0.3 mm push with a 1.5 mm brush moved the far side of the molar by 2 mm). A brush narrower than
      // that is the centre handle alone.
      const BernsteinLattice& lattice = crown_dmffd->lattice();
      double cell = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) cell = std::min(cell, lattice.padded_box().extent()[a] / lattice.cells()[a]);
      const double spacing = 2.0 * cell;
      for (const auto& [r, i] : inside) {
        if (drag.handles.size() >= kMaxBrushHandles) break;
        bool apart = true;
        for (int h : drag.handles) apart = apart && (crown.vertices[h] - crown.vertices[i]).norm() >= spacing;
        if (!apart) continue;
        const double x = 1.0 - (r / radius) * (r / radius);
        drag.handles.push_back(i);
        drag.weights.push_back(std::pow(x, doc.params.brush_falloff_exponent));  // smooth falloff
      }
    } else {
      drag.handles.push_back(vertex);
      drag.weights.push_back(1.0);
    }
    drag.t_Q = thickness.inside[vertex] ? -thickness.value[vertex] : thickness.value[vertex];
    Vec3 n = crown.vertices[vertex] - thickness.closest[vertex];  // from the abutment to the crown
    if (thickness.inside[vertex]) n = -n;
    drag.n_Q = n.norm() > 1e-9 ? Vec3(n.normalized()) : vertex_normals(crown)[vertex];
    drag.region = labels.region[vertex];
  }

  /// Crown DMFFD and linkage for the drag's total displacement D.
  void move_to(const Vec3& D, StageTimings& t) {
    if (!D.allFinite()) throw InputError("drag displacement must be finite");
    auto t0 = Clock::now();
    const Vec3 delta = D - drag.applied_crown;
    std::vector<Vec3>& disp = drag.scratch;
    disp.resize(drag.handles.size());
    for (size_t k = 0; k < drag.handles.size(); ++k) disp[k] = drag.weights[k] * delta;
    crown_dmffd->drag(drag.handles, disp, crown.vertices);
    drag.applied_crown = D;
    t.dmffd_crown_ms += ms_since(t0);

    t0 = Clock::now();
    drag.last = linkage_displacement(D, tooth_frame.frame, scale.paper, doc.params.linkage, drag.t_Q, drag.n_Q,
                                     doc.params.ranges.of(drag.region));
    const Vec3 abut_delta = drag.last.d - drag.applied_abutment;
    for (size_t k = 0; k < drag.handles.size(); ++k) disp[k] = drag.weights[k] * abut_delta;
    abutment_dmffd->drag(drag.handles, disp, abutment.vertices);
    for (int v : margin) abutment.vertices[v] = doc.abutment_reference[v];  // the margin stays
    drag.applied_abutment = drag.last.d;
    t.dmffd_abutment_ms += ms_since(t0);
  }

  /// The thickness loop on the current crown, then the crown's thickness measured again. Returns the
  /// loop's iterations.
  int loop(int max_iterations, StageTimings& t) {
    ThicknessLoop l(crown.vertices, abutment.vertices, *local_dmffd, loop_context(), max_iterations);
    return run_loop(l, std::numeric_limits<int>::max(), t);
  }
  /// Runs `l` for up to `iterations` more iterations (its timings added to `t` as they grow), then
  /// measures the crown's thickness again. Returns the iterations it ran this time.
  int run_loop(ThicknessLoop& l, int iterations, StageTimings& t) {
    const LoopResult before = l.result();
    l.run(iterations);
    const LoopResult r = l.result();
    t.iterations += r.iterations - before.iterations;
    t.thickness_ms += r.thickness_ms - before.thickness_ms;
    t.dmffd_abutment_ms += r.dmffd_ms - before.dmffd_ms;
    t.erosion += r.erosion - before.erosion;
    t.smoothing_ms += r.smoothing_ms - before.smoothing_ms;
    const auto t0 = Clock::now();
    // The solve measured its judged crown vertices on the meter's surface: the meter starts from those
    // answers and searches again only what moved after that evaluation.
    if (const ThicknessSolveResult* sr = l.solve_result()) {
      if (meter)
        meter->seed(sr->judged_vertices, sr->judged_hits, crown.vertices, sr->hits_surface, sr->hits_generation);
      solved_positions = abutment.vertices;
      solved_crossings = sr->crossings;
    }
    thickness = measure_crown_thickness(crown.vertices, abutment.vertices, loop_context());
    thickness_key = positions_key(crown.vertices, abutment.vertices);
    ++thickness_serial;
    t.thickness_ms += ms_since(t0);
    return r.iterations - before.iterations;
  }

  void update(const Vec3& D, int live_iterations) {
    if (!drag.active) throw InputError("no drag in progress: begin_drag first");
    const auto t0 = Clock::now();
    StageTimings t;
    move_to(D, t);
    const int q = drag.vertex;  // the linkage limit is judged on what the linkage asked, before it is held
    drag.needed_depth = (doc.abutment_reference[q] - abutment.vertices[q]).dot(reference_normals[q]);
    limit_reduction(abutment.vertices, doc.abutment_reference, reference_normals, doc.params.max_abutment_reduction);
    // A scripted edit (no live iterations) goes straight on to finish(), whose loop places the abutment
    // afresh: a loop here would be thrown away.
    drag.solved = false;
    drag.paused.reset();
    if (live_iterations > 0) {
      // The loop with finish()'s cap, paused after `live_iterations`: finish() goes on with it.
      auto l = std::make_unique<ThicknessLoop>(crown.vertices, abutment.vertices, *local_dmffd, loop_context(),
                                               doc.params.max_iterations);
      run_loop(*l, live_iterations, t);
      drag.solved = l->finished();
      if (!drag.solved) drag.paused = std::move(l);
    }
    t.total_ms = ms_since(t0);
    t.converged = live_iterations > 0 && thickness_report().all_in_range;
    timings = t;
  }

  void finish(const std::string& description) {
    if (!drag.active) throw InputError("no drag in progress: begin_drag first");
    const auto t0 = Clock::now();
    StageTimings t = timings;
    // The linkage limit: how far the abutment under the drag had to retreat inside the initial abutment.
    const int q = drag.vertex;
    const double depth =
        std::max(drag.needed_depth, (doc.abutment_reference[q] - abutment.vertices[q]).dot(reference_normals[q]));
    if (drag.paused) {
      // Taken out first: if it throws, a second end_drag solves afresh instead of resuming a failed solve.
      const std::unique_ptr<ThicknessLoop> paused = std::move(drag.paused);
      run_loop(*paused, std::numeric_limits<int>::max(), t);
    } else if (!drag.solved) {
      (void)limit_reduction(abutment.vertices, doc.abutment_reference, reference_normals,
                            doc.params.max_abutment_reduction);
      loop(doc.params.max_iterations, t);
    }
    t.total_ms += ms_since(t0);
    const ThicknessReport report = thickness_report();
    t.converged = report.all_in_range;
    timings = t;
    std::vector<std::string> w;
    if (depth > doc.params.max_abutment_reduction) {
      const double t_here = thickness.inside[q] ? -thickness.value[q] : thickness.value[q];
      const ThicknessRange& range = doc.params.ranges.of(drag.region);
      std::ostringstream s;
      s << "drag " << description << " is beyond the linkage limit: the abutment would have to retreat " << mm(depth)
        << " mm inside the initial abutment (limit " << mm(doc.params.max_abutment_reduction)
        << " mm, max_abutment_reduction); the thickness there is " << mm(t_here) << " mm";
      if (t_here < range.lo) s << ", below the " << mm(range.lo) << " mm minimum";
      s << ". Consider a smaller edit or another treatment";
      w.push_back(s.str());
    }
    if (!t.converged) w.push_back(out_of_range_warning("after " + description));
    if (auto c = crossing_warning("after " + description)) w.push_back(*c);
    set_warnings(std::move(w));
    drag.active = false;
    Document d = doc;
    sync_document();
    Document next = doc;
    next.description = description;
    doc = std::move(d);
    commit(std::move(next));
  }

  void cancel() {
    if (!drag.active) return;
    drag.active = false;
    drag.paused.reset();
    rebuild_derived();
  }

  int resolve(const Edit& e) const {
    require_abutment();
    switch (e.anchor) {
      case Edit::Anchor::Landmark:
        return doc.landmarks[landmark_index(e.landmark)]->vertex;
      case Edit::Anchor::Occlusal: {
        int best = -1;
        double best_z = -1e300;
        for (int v = 0; v < crown.num_vertices(); ++v) {
          if (labels.in_margin_band[v]) continue;
          const double z = tooth_frame.frame.to_local(crown.vertices[v]).z();
          if (z > best_z) {
            best_z = z;
            best = v;
          }
        }
        return best;
      }
      case Edit::Anchor::Point: {
        int best = -1;
        double best_d = 1e300;
        for (int v = 0; v < crown.num_vertices(); ++v) {
          const double d = (crown.vertices[v] - e.point).squaredNorm();
          if (d < best_d) {
            best_d = d;
            best = v;
          }
        }
        if (std::sqrt(best_d) > 2.0)
          throw InputError("edit point [" + mm(e.point.x()) + ", " + mm(e.point.y()) + ", " + mm(e.point.z()) +
                           "] is " + mm(std::sqrt(best_d)) + " mm from the crown: give a point within 2 mm of it");
        return best;
      }
    }
    return -1;
  }
};

// ---- public API ------------------------------------------------------------------------------------------
DesignSession::DesignSession() : impl_(std::make_unique<Impl>()) {}
DesignSession::~DesignSession() = default;
DesignSession::DesignSession(DesignSession&&) noexcept = default;
DesignSession& DesignSession::operator=(DesignSession&&) noexcept = default;

void DesignSession::load_tooth(const std::string& path) {
  ReadResult r = read_mesh(path);  // throws InputError before anything changes
  if (r.mesh.num_faces() < 4) throw InputError(path + ": too few faces for a tooth");
  require_plausible_tooth(r.mesh, path);  // one tooth crown in mm with one margin loop, or a clear refusal
  impl_->start_tooth(std::move(r.mesh), std::filesystem::path(path).filename().string(), path, std::move(r.warnings));
}

void DesignSession::set_tooth(TriMesh mesh, const std::string& name, std::vector<std::string> load_warnings) {
  if (mesh.num_faces() < 4) throw InputError(name + ": too few faces for a tooth");
  impl_->start_tooth(std::move(mesh), name, "", std::move(load_warnings));
}

bool DesignSession::has_tooth() const {
  return !impl_->tooth.empty();
}
const std::string& DesignSession::tooth_name() const {
  return impl_->name;
}
const TriMesh& DesignSession::tooth() const {
  return impl_->tooth;
}

void DesignSession::set_landmark(char id, const Vec3& seed) {
  Impl& m = *impl_;
  m.require_tooth();
  if (m.drag.active) throw InputError("finish the drag before picking landmarks");
  const int i = landmark_index(id);
  if (!seed.allFinite()) throw InputError(std::string("seed for ") + id + " must be finite");
  SefOptions so;
  so.label = std::string("seed for ") + id;
  const SefResult r = pick_feature(m.tooth, m.topology, m.gaussian(), seed, so);
  Document d = m.doc;
  d.landmarks[i] = LandmarkPick{seed, r.vertex, r.point, r.gaussian_curvature, r.reason};
  d.description = std::string("pick ") + id;
  m.commit_landmarks(std::move(d), {});
}

void DesignSession::auto_landmarks() {
  Impl& m = *impl_;
  m.require_tooth();
  if (m.drag.active) throw InputError("finish the drag before picking landmarks");
  Document d = m.doc;
  d.description = "auto landmarks";
  std::vector<std::string> notes;
  const std::optional<Landmarks> sidecar = m.path.empty() ? std::nullopt : read_sidecar_landmarks(m.path);
  if (sidecar) {
    // The bundled teeth carry approximate seeds; SEF refines each.
    for (int i = 0; i < 4; ++i) {
      SefOptions so;
      so.label = std::string("sidecar seed for ") + Landmarks::name(i);
      const SefResult r = pick_feature(m.tooth, m.topology, m.gaussian(), (*sidecar)[i], so);
      d.landmarks[i] = LandmarkPick{(*sidecar)[i], r.vertex, r.point, r.gaussian_curvature, r.reason};
    }
    notes.push_back("landmarks from the seeds in " + sidecar_path(m.path) + ", refined by SEF");
  } else {
    const AutoLandmarks a = crownlink::auto_landmarks(m.tooth, m.topology);
    for (int i = 0; i < 4; ++i) {
      const SefResult& r = a.picks[i];
      d.landmarks[i] = LandmarkPick{r.seed, r.vertex, r.point, r.gaussian_curvature, r.reason};
    }
    notes = a.notes;
  }
  d.landmark_notes = notes;
  m.commit_landmarks(std::move(d), notes);
}

void DesignSession::flip_frame_z() {
  Impl& m = *impl_;
  m.require_frame();
  if (m.drag.active) throw InputError("finish the drag before flipping the frame");
  Document d = m.doc;
  d.flip_z = !d.flip_z;
  d.description = d.flip_z ? "flip Z" : "flip Z back";
  std::vector<std::string> notes = d.landmark_notes;
  m.commit_landmarks(std::move(d), std::move(notes));
}

bool DesignSession::frame_z_flipped() const {
  return impl_->doc.flip_z;
}

std::optional<LandmarkPick> DesignSession::landmark(char id) const {
  return impl_->doc.landmarks[landmark_index(id)];
}
bool DesignSession::has_landmarks() const {
  const auto& l = impl_->doc.landmarks;
  return std::all_of(l.begin(), l.end(), [](const auto& p) { return p.has_value(); });
}
bool DesignSession::has_frame() const {
  return impl_->frame_valid;
}
const LocalFrame& DesignSession::frame() const {
  return impl_->tooth_frame.frame;
}
const LocalBox& DesignSession::box() const {
  return impl_->tooth_frame.box;
}
const RegionLabels& DesignSession::labels() const {
  return impl_->labels;
}
const std::vector<std::string>& DesignSession::frame_notes() const {
  return impl_->frame_notes;
}

void DesignSession::set_params(const DesignParams& params) {
  Impl& m = *impl_;
  params.validate();
  if (m.drag.active) throw InputError("finish the drag before changing parameters");
  const bool regenerate = m.doc.has_abutment;
  Document previous = m.doc;
  Document d = m.doc;
  d.params = params;
  d.description = "change parameters";
  m.doc = d;
  try {
    m.rebuild_derived();
  } catch (...) {
    m.doc = std::move(previous);
    m.rebuild_derived();
    throw;
  }
  m.doc = std::move(previous);
  m.commit(std::move(d));
  if (regenerate) m.generate();
}

const DesignParams& DesignSession::params() const {
  return impl_->doc.params;
}

void DesignSession::generate_abutment() {
  if (impl_->drag.active) throw InputError("finish the drag before regenerating the abutment");
  impl_->generate();
  impl_->rebuild_derived();
}
bool DesignSession::has_abutment() const {
  return impl_->doc.has_abutment;
}

void DesignSession::begin_drag(int vertex, double brush_radius) {
  impl_->begin(vertex, brush_radius);
}
void DesignSession::update_drag(const Vec3& displacement) {
  impl_->update(displacement, 2);
}
void DesignSession::end_drag() {
  Impl& m = *impl_;
  std::ostringstream s;
  s << "drag vertex " << m.drag.vertex << " by " << mm(m.drag.applied_crown.norm()) << " mm";
  if (m.drag.radius > 0) s << " (brush " << mm(m.drag.radius, 1) << " mm)";
  m.finish(s.str());
}
void DesignSession::cancel_drag() {
  impl_->cancel();
}
bool DesignSession::dragging() const {
  return impl_->drag.active;
}

void DesignSession::apply_edit(const Edit& edit) {
  Impl& m = *impl_;
  const int v = m.resolve(edit);
  Vec3 D;
  if (edit.kind == Edit::Kind::Normal) {
    if (!std::isfinite(edit.normal)) throw InputError("edit amount must be finite");
    D = vertex_normals(m.crown)[v] * edit.normal;
  } else {
    if (!edit.move.allFinite()) throw InputError("edit move must be finite");
    D = edit.move_in_local_frame ? m.tooth_frame.frame.dir_to_world(edit.move) : edit.move;
  }
  m.begin(v, edit.radius);
  try {
    m.update(D, 0);
    m.finish(edit.describe());
  } catch (...) {
    m.cancel();
    throw;
  }
}

int DesignSession::resolve_anchor(const Edit& edit) const {
  return impl_->resolve(edit);
}

const TriMesh& DesignSession::crown() const {
  return impl_->crown;
}
const TriMesh& DesignSession::abutment() const {
  return impl_->abutment;
}

TriMesh DesignSession::closed_abutment() const {
  impl_->require_abutment();
  if (impl_->margin.empty()) return impl_->abutment;
  auto& e = impl_->export_meshes_of_now();
  if (!e.closed_abutment) {
    SelfIntersections crossings;
    e.closed_abutment =
        close_loop_without_crossings(impl_->abutment, impl_->margin, impl_->tooth_frame.frame.z, {}, &crossings);
    e.closed_abutment_crossings = std::move(crossings);
  }
  return *e.closed_abutment;
}

TriMesh DesignSession::inner_crown() const {
  impl_->require_abutment();
  auto& e = impl_->export_meshes_of_now();
  // Where a crease of the abutment is sharper than the gap the plain offset would cross itself.
  // The margin line's offset directions smoothed along it, as the abutment's margin line (the crown
  // solid's band joins the offset line to the crown's margin).
  if (!e.inner_crown) {
    CrossingFreeOffset offset = offset_without_crossings(impl_->abutment, impl_->doc.params.cement_gap, 8,
                                                         NormalWeighting::Angle, kMarginLineSmoothing);
    e.inner_crown = std::move(offset.mesh);
    e.inner_crown_crossings = std::move(offset.crossings);
  }
  return *e.inner_crown;
}

TriMesh DesignSession::crown_solid() const {
  impl_->require_abutment();
  if (impl_->margin.empty())
    throw InputError("the tooth has no margin loop (a closed mesh): a crown solid needs an open crown");
  auto& e = impl_->export_meshes_of_now();
  if (!e.crown_solid) {
    SelfIntersections crossings;
    e.crown_solid = crownlink::crown_solid(impl_->crown, inner_crown(), impl_->margin, &crossings);
    e.crown_solid_crossings = std::move(crossings);
  }
  return *e.crown_solid;
}

DesignSession::ExportCrossings DesignSession::export_crossings() const {
  const TriMesh closed = closed_abutment(), inner = inner_crown(), solid = crown_solid();  // built once per state
  const auto& e = impl_->export_meshes_of_now();
  ExportCrossings x;
  x.closed_abutment = e.closed_abutment_crossings ? *e.closed_abutment_crossings : find_self_intersections(closed);
  x.inner_crown = e.inner_crown_crossings ? *e.inner_crown_crossings : find_self_intersections(inner);
  x.crown_solid = e.crown_solid_crossings ? *e.crown_solid_crossings : find_self_intersections(solid);
  return x;
}

const ThicknessField& DesignSession::thickness() const {
  return impl_->thickness;
}
ThicknessReport DesignSession::thickness_report() const {
  return impl_->thickness_report();
}
ForcedTooThick DesignSession::forced_too_thick() const {
  return impl_->forced();
}
std::optional<ForcedTooThick> DesignSession::forced_too_thick_if_known() const {
  return impl_->forced_if_known();
}
const StageTimings& DesignSession::last_timings() const {
  return impl_->timings;
}
const std::vector<std::string>& DesignSession::warnings() const {
  return impl_->warnings;
}
const std::vector<std::string>& DesignSession::all_warnings() const {
  return impl_->all_warnings;
}

const std::vector<Vec3>& DesignSession::crown_lattice_points() const {
  static const std::vector<Vec3> none;
  return impl_->crown_dmffd ? impl_->crown_dmffd->lattice().control_points() : none;
}
std::array<int, 3> DesignSession::crown_lattice_cells() const {
  return impl_->doc.params.crown_lattice;
}

bool DesignSession::can_undo() const {
  return impl_->position > 1 && !impl_->drag.active;
}
bool DesignSession::can_redo() const {
  return impl_->position < static_cast<int>(impl_->history.size()) && !impl_->drag.active;
}
void DesignSession::undo() {
  if (!can_undo()) return;
  Impl& m = *impl_;
  --m.position;
  m.doc = m.history[m.position - 1];
  m.rebuild_derived();
  ++m.revision;
  m.set_warnings({});
}
void DesignSession::redo() {
  if (!can_redo()) return;
  Impl& m = *impl_;
  ++m.position;
  m.doc = m.history[m.position - 1];
  m.rebuild_derived();
  ++m.revision;
  m.set_warnings({});
}
std::vector<std::string> DesignSession::history() const {
  std::vector<std::string> h;
  for (const auto& d : impl_->history) h.push_back(d.description);
  return h;
}
int DesignSession::history_position() const {
  return impl_->position;
}
bool DesignSession::modified() const {
  return impl_->revision != impl_->saved_revision;
}
long long DesignSession::revision() const {
  return impl_->revision;
}

// ---- session files ---------------------------------------------------------------------------------------
void DesignSession::save(const std::string& path) {
  save_copy(path);
  impl_->saved_revision = impl_->revision;
}

void DesignSession::mark_unsaved() {
  impl_->saved_revision = -1;
}

void DesignSession::save_copy(const std::string& path) const {
  const Impl& m = *impl_;
  m.require_tooth();
  if (m.drag.active) throw InputError("finish the drag before saving");
  json::Value s = json::Value::object();
  s["format"] = "crownlink-session";
  s["version"] = 1;
  s["tooth_name"] = m.name;
  s["tooth_path"] = m.path;
  json::Value tooth = json::Value::object();
  tooth["vertices"] = positions_to_json(m.tooth.vertices);
  json::Value::Array faces;
  faces.reserve(m.tooth.faces.size() * 3);
  for (const Triangle& f : m.tooth.faces)
    for (int c : f) faces.emplace_back(c);
  tooth["faces"] = json::Value(std::move(faces));
  s["tooth"] = std::move(tooth);
  json::Value lm = json::Value::object();
  for (int i = 0; i < 4; ++i) {
    if (!m.doc.landmarks[i]) continue;
    const LandmarkPick& p = *m.doc.landmarks[i];
    json::Value o = json::Value::object();
    o["seed"] = json::Value(p.seed);
    o["vertex"] = p.vertex;
    o["point"] = json::Value(p.point);
    o["gaussian_curvature"] = p.gaussian_curvature;
    o["why"] = p.why;
    lm[std::string(1, static_cast<char>('A' + i))] = std::move(o);
  }
  s["landmarks"] = std::move(lm);
  json::Value notes = json::Value::array();
  for (const auto& n : m.doc.landmark_notes) notes.push_back(n);
  s["landmark_notes"] = std::move(notes);
  s["flip_z"] = m.doc.flip_z;
  s["params"] = params_to_json(m.doc.params);
  s["has_abutment"] = m.doc.has_abutment;
  s["crown"] = positions_to_json(m.doc.crown);
  s["crown_lattice"] = positions_to_json(m.doc.crown_lattice);
  if (m.doc.has_abutment) {
    s["abutment"] = positions_to_json(m.doc.abutment);
    s["abutment_reference"] = positions_to_json(m.doc.abutment_reference);
    s["abutment_lattice"] = positions_to_json(m.doc.abutment_lattice);
  }
  json::Value hist = json::Value::array();
  for (const auto& h : history()) hist.push_back(h);
  s["history"] = std::move(hist);
  write_file_atomically(path, json::dump(s, -1));
}

void DesignSession::load(const std::string& path) {
  const json::Value s = json::parse_file(path);
  if (!s.is_object() || !s.find("format") || !s.at("format").is_string() ||
      s.at("format").as_string() != "crownlink-session")
    throw InputError(path + ": not a CrownLink session file (no \"format\": \"crownlink-session\")");
  if (s.at("version", path).as_int(path + ".version") != 1)
    throw InputError(path + ": session version " + std::to_string(s.at("version").as_int()) + " is not supported");
  TriMesh tooth;
  const json::Value& t = s.at("tooth", path);
  const auto& va = t.at("vertices", path + ".tooth").as_array(path + ".tooth.vertices");
  if (va.size() % 3 != 0) throw InputError(path + ".tooth.vertices: not a multiple of 3 numbers");
  tooth.vertices = positions_from_json(t.at("vertices"), path + ".tooth.vertices", va.size() / 3);
  const auto& fa = t.at("faces", path + ".tooth").as_array(path + ".tooth.faces");
  if (fa.size() % 3 != 0) throw InputError(path + ".tooth.faces: not a multiple of 3 indices");
  for (size_t i = 0; i < fa.size(); i += 3) {
    Triangle f{fa[i].as_int(path + ".tooth.faces"), fa[i + 1].as_int(path + ".tooth.faces"),
               fa[i + 2].as_int(path + ".tooth.faces")};
    for (int c : f)
      if (c < 0 || c >= tooth.num_vertices()) throw InputError(path + ".tooth.faces: index out of range");
    tooth.faces.push_back(f);
  }
  if (tooth.num_faces() < 4) throw InputError(path + ": the session's tooth has too few faces");
  const size_t nv = tooth.vertices.size();

  Document d;
  d.params = params_from_json(s.at("params", path), {}, path + ".params");
  for (int i = 0; i < 4; ++i) {
    const std::string key(1, static_cast<char>('A' + i));
    const json::Value* l = s.at("landmarks", path).find(key);
    if (!l) continue;
    const std::string what = path + ".landmarks." + key;
    LandmarkPick p;
    p.seed = l->at("seed", what).as_vec3(what + ".seed");
    p.vertex = l->at("vertex", what).as_int(what + ".vertex");
    if (p.vertex < 0 || p.vertex >= static_cast<int>(nv)) throw InputError(what + ".vertex out of range");
    p.point = l->at("point", what).as_vec3(what + ".point");
    p.gaussian_curvature = l->at("gaussian_curvature", what).as_number(what);
    if (const json::Value* why = l->find("why")) p.why = why->as_string(what + ".why");
    d.landmarks[i] = p;
  }
  if (const json::Value* notes = s.find("landmark_notes"))
    for (const auto& n : notes->as_array(path + ".landmark_notes")) d.landmark_notes.push_back(n.as_string());
  if (const json::Value* flip = s.find("flip_z")) d.flip_z = flip->as_bool(path + ".flip_z");
  d.has_abutment = s.at("has_abutment", path).as_bool(path + ".has_abutment");
  d.crown = positions_from_json(s.at("crown", path), path + ".crown", nv);
  {
    const auto& cl = s.at("crown_lattice", path).as_array(path + ".crown_lattice");
    d.crown_lattice = positions_from_json(s.at("crown_lattice"), path + ".crown_lattice", cl.size() / 3);
  }
  if (d.has_abutment) {
    d.abutment = positions_from_json(s.at("abutment", path), path + ".abutment", nv);
    d.abutment_reference = positions_from_json(s.at("abutment_reference", path), path + ".abutment_reference", nv);
    const auto& al = s.at("abutment_lattice", path).as_array(path + ".abutment_lattice");
    d.abutment_lattice = positions_from_json(s.at("abutment_lattice"), path + ".abutment_lattice", al.size() / 3);
  }
  d.description = "open session " + std::filesystem::path(path).filename().string();

  // Build into a fresh session; swap in only when everything is consistent.
  DesignSession fresh;
  Impl& f = *fresh.impl_;
  f.start_tooth(std::move(tooth), s.at("tooth_name", path).as_string(path + ".tooth_name"),
                s.find("tooth_path") ? s.at("tooth_path").as_string() : std::string(), {});
  const std::array<int, 3>& cells = d.params.crown_lattice;
  const size_t lattice_points =
      (static_cast<size_t>(cells[0]) + 1) * (static_cast<size_t>(cells[1]) + 1) * (static_cast<size_t>(cells[2]) + 1);
  if (!d.crown_lattice.empty() && d.crown_lattice.size() != lattice_points)
    throw InputError(path + ".crown_lattice does not match params.crown_lattice");
  if (d.has_abutment && !d.abutment_lattice.empty() && d.abutment_lattice.size() != lattice_points)
    throw InputError(path + ".abutment_lattice does not match params.crown_lattice");
  f.doc = d;
  f.history.clear();
  f.history.push_back(d);
  f.position = 1;
  try {
    f.rebuild_derived();
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  f.saved_revision = f.revision;
  *this = std::move(fresh);
}

ExportPaths DesignSession::export_all(const std::string& dir) const {
  impl_->require_abutment();
  if (impl_->drag.active) throw InputError("finish the drag before exporting");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create folder " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  ExportPaths p;
  p.crown = (d / "crown.stl").string();
  p.abutment = (d / "abutment.stl").string();
  p.inner_crown = (d / "inner_crown.stl").string();
  p.crown_solid = (d / "crown_solid.stl").string();
  // Build everything first, so a failure writes nothing.
  const TriMesh closed = closed_abutment();
  const TriMesh inner = inner_crown();
  const TriMesh solid = crown_solid();
  write_stl(impl_->crown, p.crown);
  write_stl(closed, p.abutment);
  write_stl(inner, p.inner_crown);
  write_stl(solid, p.crown_solid);
  return p;
}

}  // namespace crownlink
