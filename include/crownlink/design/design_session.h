#pragma once
/// @file design_session.h
/// The design session: the one place where design state lives (the GUI and the CLI drive it).
/// It holds the standard tooth, the landmarks and frame, the crown and abutment, the lattices, the
/// parameters, the thickness field and the undo history, and it saves/loads session files.
///
/// The workflow (DESIGN.md "The pipeline"): load_tooth → set_landmark ×4 or auto_landmarks → (frame and
/// classes follow) → generate_abutment → drags / edits → exports. Every state-changing call is one
/// undoable step. A call that throws InputError leaves the session exactly as it was.
#include <crownlink/design/design_params.h>
#include <crownlink/design/edits.h>
#include <crownlink/design/thickness.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/frame/local_frame.h>
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/self_intersection.h>
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace crownlink {

/// Per-stage timings of the last update, like the paper's Table 1 (ms).
struct StageTimings {
  double dmffd_crown_ms = 0;     ///< crown DMFFD (the drag itself)
  double dmffd_abutment_ms = 0;  ///< abutment update: linkage + local DMFFD (paper) or erosion solve (CrownLink)
  double thickness_ms = 0;       ///< thickness detection
  double smoothing_ms = 0;       ///< abutment smoothing
  double total_ms = 0;
  /// dmffd_abutment_ms's erosion solve by stage (our loop; zero with the paper's, and the linkage's DMFFD
  /// before our loop is not in it).
  ErosionStageTimes erosion{};
  int iterations = 0;     ///< thickness-loop iterations
  bool converged = true;  ///< everything outside the margin band in range
};

/// One landmark after SEF.
struct LandmarkPick {
  Vec3 seed = Vec3::Zero();   ///< where the user clicked (mm)
  int vertex = -1;            ///< the picked vertex
  Vec3 point = Vec3::Zero();  ///< its position
  double gaussian_curvature = 0;
  std::string why;  ///< how SEF chose it (for the GUI)
};

/// Paths written by export_all.
struct ExportPaths {
  std::string crown, abutment, inner_crown, crown_solid;
};

/// The whole design state; see the file comment.
class DesignSession {
 public:
  DesignSession();
  ~DesignSession();
  DesignSession(DesignSession&&) noexcept;
  DesignSession& operator=(DesignSession&&) noexcept;
  DesignSession(const DesignSession&) = delete;
  DesignSession& operator=(const DesignSession&) = delete;

  // ---- 1. the tooth ------------------------------------------------------------------------------------
  /// Reads a tooth (STL/PLY/OBJ, mm) and starts a new design on it. @throws InputError; nothing changes.
  void load_tooth(const std::string& path);
  /// Starts a new design on a mesh already in memory.
  void set_tooth(TriMesh mesh, const std::string& name, std::vector<std::string> load_warnings = {});
  [[nodiscard]] bool has_tooth() const;
  [[nodiscard]] const std::string& tooth_name() const;
  [[nodiscard]] const TriMesh& tooth() const;  ///< the standard tooth as loaded

  // ---- 2. landmarks ------------------------------------------------------------------------------------
  /// Picks landmark 'A'..'D' by SEF from a click point near the surface. @throws InputError (seed too far
  /// from the surface, unknown landmark); nothing changes.
  void set_landmark(char id, const Vec3& seed);
  /// All four landmarks from the mesh alone (sidecar seeds beside the tooth file when present).
  void auto_landmarks();
  [[nodiscard]] std::optional<LandmarkPick> landmark(char id) const;
  [[nodiscard]] bool has_landmarks() const;  ///< all four

  // ---- 3. frame and classes (valid once all four landmarks are set) ---------------------------------------
  [[nodiscard]] bool has_frame() const;
  [[nodiscard]] const LocalFrame& frame() const;
  [[nodiscard]] const LocalBox& box() const;  ///< the tooth's box in local coordinates
  [[nodiscard]] const RegionLabels& labels() const;
  [[nodiscard]] const std::vector<std::string>& frame_notes() const;
  /// Reverses the frame's Z (and Y, so it stays right-handed; X stays along AB): the user's override
  /// when the automatic orientation (or, on a closed mesh, the pick order) points Z the wrong way. One
  /// undoable step; like a new landmark it starts the design afresh on the new frame (the abutment and
  /// the crown edits are dropped). @throws InputError (no frame, a drag in progress); nothing changes.
  void flip_frame_z();
  /// True while the user's flip is in effect (it stays when a landmark is re-picked; saved in session files).
  [[nodiscard]] bool frame_z_flipped() const;

  // ---- 4. parameters and the initial abutment ----------------------------------------------------------
  /// @throws InputError (DesignParams::validate); nothing changes. Regenerates the abutment if there is one.
  void set_params(const DesignParams& params);
  [[nodiscard]] const DesignParams& params() const;
  /// Initial abutment (Sec. 3) and the thickness loop to bring it into range. Discards crown edits? No:
  /// the current crown stays; the abutment is rebuilt from it.
  void generate_abutment();
  [[nodiscard]] bool has_abutment() const;

  // ---- 5. design -----------------------------------------------------------------------------------------
  /// Starts dragging crown vertex `vertex` (brush radius in mm, 0 = the vertex alone).
  void begin_drag(int vertex, double brush_radius = 0.0);
  /// Live update: the dragged vertex is displaced by `displacement` (world mm) from where it was at
  /// begin_drag. Crown DMFFD + linkage + the thickness loop, paused after two iterations when it needs
  /// more (fast, for mouse moves: the abutment shown is the loop's state there).
  void update_drag(const Vec3& displacement);
  /// Ends the drag: the thickness loop runs to convergence; the drag becomes one history step. The last
  /// update_drag's loop is not run again: one that ended is kept, one that paused goes on from where it
  /// paused, so the result is the scripted edit's (apply_edit of the same displacement).
  void end_drag();
  /// Abandons the current drag (back to the state at begin_drag).
  void cancel_drag();
  [[nodiscard]] bool dragging() const;
  /// A scripted edit (= begin_drag, update_drag, end_drag). @throws InputError (unknown landmark, point
  /// far from the tooth, non-finite amounts); nothing changes.
  void apply_edit(const Edit& edit);
  /// The crown vertex an edit's "at" refers to.
  [[nodiscard]] int resolve_anchor(const Edit& edit) const;

  // ---- results -------------------------------------------------------------------------------------------
  [[nodiscard]] const TriMesh& crown() const;     ///< the designed outer surface
  [[nodiscard]] const TriMesh& abutment() const;  ///< open abutment surface (same connectivity as crown)
  [[nodiscard]] TriMesh closed_abutment() const;  ///< watertight: closed at its base
  [[nodiscard]] TriMesh inner_crown() const;      ///< abutment offset outward by the cement gap
  [[nodiscard]] TriMesh crown_solid() const;      ///< watertight restoration: outer + inner + margin band
  /// find_self_intersections() of closed_abutment(), inner_crown() and crown_solid().
  struct ExportCrossings {
    SelfIntersections closed_abutment, inner_crown, crown_solid;
  };
  /// The three meshes' crossings, kept from the searches that built them (each mesh is built once per
  /// design state), so that a report does not search them again. Throws as crown_solid().
  [[nodiscard]] ExportCrossings export_crossings() const;
  /// Crown-side point-to-surface thickness at every crown vertex (crown to abutment; the ceramic is
  /// thinner by the cement gap).
  [[nodiscard]] const ThicknessField& thickness() const;
  [[nodiscard]] ThicknessReport thickness_report() const;
  /// The too-thick vertices no abutment meeting the minima could put in range (thickness_bound.h); about
  /// a second on a molar, so reports call it, the drag loop does not. Remembered until the thickness
  /// changes (a second call costs nothing).
  [[nodiscard]] ForcedTooThick forced_too_thick() const;
  /// forced_too_thick() when it was computed for the current thickness, else nothing; never computes.
  [[nodiscard]] std::optional<ForcedTooThick> forced_too_thick_if_known() const;
  [[nodiscard]] const StageTimings& last_timings() const;
  /// Warnings of the last operation (e.g. a drag beyond the linkage limit), cleared by the next one.
  [[nodiscard]] const std::vector<std::string>& warnings() const;
  /// All warnings since the tooth was loaded, oldest first.
  [[nodiscard]] const std::vector<std::string>& all_warnings() const;
  /// The crown lattice control points P (world mm) and its cells, for display.
  [[nodiscard]] const std::vector<Vec3>& crown_lattice_points() const;
  [[nodiscard]] std::array<int, 3> crown_lattice_cells() const;

  // ---- history -------------------------------------------------------------------------------------------
  [[nodiscard]] bool can_undo() const;
  [[nodiscard]] bool can_redo() const;
  void undo();
  void redo();
  /// Descriptions of the steps, oldest first; history_position() of them are applied. At most 200 steps
  /// (and about 512 MiB of them) are kept: beyond that the oldest after the first, the load, are dropped.
  [[nodiscard]] std::vector<std::string> history() const;
  [[nodiscard]] int history_position() const;
  /// True when something changed since the last save / load.
  [[nodiscard]] bool modified() const;
  /// A counter that increases with every change of the design (for autosave and redraws).
  [[nodiscard]] long long revision() const;

  // ---- files ---------------------------------------------------------------------------------------------
  /// Saves the whole session (JSON with the meshes embedded), atomically. @throws IoError.
  void save(const std::string& path);
  /// Writes the session file exactly like save() but leaves modified() as it is: the GUI's autosave to
  /// its recovery file, which must not pass for the user's save. @throws IoError, InputError (no tooth, a
  /// drag in progress).
  void save_copy(const std::string& path) const;
  /// Makes modified() true until the next save or load: a design restored from a recovery file was never
  /// saved by the user, so quitting must still ask.
  void mark_unsaved();
  /// Loads a session file; the reopened design is identical. @throws InputError; nothing changes.
  void load(const std::string& path);
  /// Writes crown.stl, abutment.stl, inner_crown.stl, crown_solid.stl into `dir` (created), each
  /// atomically. @throws IoError / InputError (no abutment yet).
  ExportPaths export_all(const std::string& dir) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace crownlink
