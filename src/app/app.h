#pragma once
/// @file app.h
/// The technician's application: one window, the 3D view between two panels, the six-step workflow.
/// All UI state lives in AppState, owned by App (no globals); the design lives in the SessionWorker's
/// DesignSession and reaches the UI as snapshots.
#include <crownlink/geometry/undercut.h>
#include <crownlink/viewer/camera.h>
#include <crownlink/viewer/file_browser.h>
#include <crownlink/viewer/picking.h>
#include <crownlink/viewer/renderer.h>

#include <array>
#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app_options.h"
#include "recovery.h"
#include "session_worker.h"

struct GLFWwindow;

namespace crownlink::viewer {
class OffscreenTarget;
}

namespace crownlink::app {

/// What a left click in the view does.
enum class Tool {
  Navigate,      ///< left drag orbits everywhere
  PickLandmark,  ///< a click on the tooth picks landmark pick_index by SEF
  Design,        ///< a left drag on the crown deforms it (the abutment follows)
};

/// How the crown is coloured.
enum class ColorMode { Plain, Regions, Thickness };

/// What the view shows.
struct ViewSettings {
  bool show_crown = true;
  bool show_abutment = true;
  bool wireframe = false;
  bool show_frame = true;
  bool show_box = false;
  bool show_lattice = false;
  bool show_landmarks = true;
  bool show_labels = true;  ///< letters A–D at the landmarks, X/Y/Z at the axis tips
  float crown_opacity = 1.0f;
  /// The abutment coloured by undercut depth along the frame's z, the crown's path of insertion (I).
  bool show_undercuts = false;
  /// A section (C): the plane through the frame's origin + section_offset along one frame axis; the half
  /// toward the camera is cut away and the cut outlined (the crown in its colours, the abutment cyan).
  bool section = false;
  int section_axis = 1;         ///< the plane's normal: 0 the frame's x (a mesiodistal section), 1 its y
                                ///< (a buccolingual section: the buccal and lingual walls side by side)
  float section_offset = 0.0f;  ///< mm along that axis from the frame's origin
  ColorMode color = ColorMode::Plain;
  viewer::Projection projection = viewer::Projection::Perspective;
};

/// Frame-time statistics (render thread).
struct FrameStats {
  std::deque<float> recent_ms;        ///< the last 240 frames
  std::vector<float> drag_frame_ms;   ///< every frame while a drag was active
  std::vector<float> orbit_frame_ms;  ///< every frame while orbiting or panning (render cost alone)
  long long frames = 0;
  double total_ms = 0.0;
  void add(float ms, bool dragging, bool orbiting);
};

/// What a file dialog is open for.
enum class DialogPurpose { None = 0, OpenTooth, OpenSession, SaveSession, ExportDir, Screenshot, OpenLandmarks };

/// The whole UI state.
struct AppState {
  AppOptions options;
  std::shared_ptr<const DesignSnapshot> design;  ///< the snapshot on screen
  long long uploaded_serial = -1;                ///< snapshot serial on the GPU
  long long uploaded_topology = -1;
  bool colors_dirty = true;

  Tool tool = Tool::Navigate;
  int pick_index = 0;         ///< landmark being picked (0..3 = A..D)
  float brush_radius = 0.0f;  ///< mm; 0 = the vertex alone (the paper's drag), > 0 a smooth brush
  ViewSettings view;
  DesignParams param_edit;  ///< step 4's editable copy
  bool param_edit_valid = false;

  // Mouse interaction (framebuffer pixels relative to the 3D view's top-left corner).
  bool orbiting = false, panning = false;
  bool dragging = false;  ///< a crown drag is in progress (UI side)
  int drag_vertex = -1;
  glm::vec3 drag_anchor{0.0f};  ///< dragged vertex's position at the press
  glm::vec3 drag_offset{0.0f};  ///< the last displacement sent to the engine (world mm)
  glm::vec2 drag_press{0.0f};
  float drag_wpp = 0.0f;  ///< world units per pixel at the anchor
  glm::vec2 mouse{0.0f}, last_mouse{0.0f};
  bool mouse_in_view = false;
  std::optional<viewer::MeshHit> hover;
  float hover_thickness = 0.0f;
  bool hover_valid = false;

  // Files.
  std::vector<std::string> recent;
  std::string session_path;
  std::string export_dir;
  std::vector<std::string> last_exports;
  std::string last_screenshot;
  viewer::FileBrowser browser;
  std::vector<std::string> dropped;
  /// Key presses since the last frame (GLFW key, modifier bits). Kept here rather than read from ImGui,
  /// whose key state (1.86) loses a press and release that arrive within one frame.
  std::vector<std::pair<int, int>> key_presses;

  // Messages.
  std::deque<JobError> modal_errors;  ///< shown one at a time
  std::deque<std::string> toasts;     ///< short notes in the status bar
  std::string status_line;
  bool quit_requested = false;  ///< close asked; confirm when modified
  bool quit_confirm_open = false;
  bool quit_cancel = false;  ///< Esc pressed in the quit question (from the key callback)
  bool quit_now = false;
  bool show_help = false;
  bool show_metrics = false;

  // View layout (framebuffer pixels).
  int view_x = 0, view_y = 0, view_w = 1, view_h = 1;  ///< 3D view rectangle, top-left origin
  float ui_scale = 1.0f;

  FrameStats stats;
  std::chrono::steady_clock::time_point last_frame;
  bool camera_fitted = false;
  bool fold_early_steps = false;  ///< fold steps 1-3 in the next frame (the abutment just appeared)
  std::string last_status_line;   ///< what --status-file holds now
  /// Where the Flip Z button was last drawn (screen pixels x, y, w, h; zero when hidden), for scripts.
  std::array<float, 4> flip_button{0, 0, 0, 0};
  /// The same for step 4's thickness-loop combo, and for its "paper" entry while the combo is open.
  std::array<float, 4> loop_combo{0, 0, 0, 0}, paper_loop_item{0, 0, 0, 0};
  bool paper_controls = false;  ///< step 4's D_axial / D_occlusion are enabled (the edited params' loop reads them)
  int export_count = 0;         ///< exports submitted
  int screenshot_count = 0;
};

/// The application.
class App {
 public:
  explicit App(AppOptions options);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;
  /// Runs until the window closes (or the screenshot is written). Returns the exit code.
  int run();

  // Called by GLFW callbacks.
  void on_drop(int count, const char** paths);
  void on_key(int key, int action, int mods);

 private:
  bool init_window();
  void shutdown();
  void start_initial_jobs();
  void frame();
  void sync_snapshot();
  void update_colors();
  void handle_input();
  void handle_shortcuts();
  void handle_key(int key, bool ctrl, bool shift);
  void render_scene();
  /// Draws the 3D view into the bound framebuffer at viewport origin (x, y); `px` scales pixel sizes
  /// (markers, lines, the brush circle) when the view is drawn at a reduced resolution.
  void draw_scene(int x, int y, float px);
  /// Clears the docked panels' area (they are drawn without a window background: cheaper; see .cpp).
  void clear_panel_backgrounds();
  void draw_ui();
  void draw_menu();
  void draw_workflow_panel();
  // Its parts, in order (panels.cpp): each step's header and, when open, its controls.
  void draw_load_step(const DesignSnapshot& d);
  void draw_landmarks_step(const DesignSnapshot& d);
  void draw_frame_step(const DesignSnapshot& d);
  void draw_abutment_step(const DesignSnapshot& d);
  void draw_design_step(const DesignSnapshot& d);
  void draw_export_step(const DesignSnapshot& d);
  void draw_warnings_and_history(const DesignSnapshot& d);
  void draw_thickness_panel();
  // Its parts, in order (panels.cpp).
  void draw_hover_thickness(const DesignSnapshot& d) const;
  void draw_thickness_histogram(const DesignSnapshot& d, int region) const;
  void draw_region_table(const DesignSnapshot& d);
  void draw_update_timings(const DesignSnapshot& d) const;
  void draw_status_bar();
  void draw_overlays();
  void draw_modals();
  void layout();
  void write_status_file();
  void write_stats_file();
  void apply_recovery(RecoveryChoice choice);  ///< the restore dialog's answer (recovery.h)

  // File dialogs (the ImGui file browser; its answer is handled where the dialog is drawn).
  void ask_open_tooth();    ///< the bundled tooth library pinned on top
  void ask_open_session();  ///< starts in the last session's folder
  void ask_save_session();  ///< "Save session as"
  void ask_export_folder();
  void save_session_or_ask();  ///< to the current session file, or ask for one
  void export_or_ask();        ///< to --export-dir / the last folder, or ask for one

  // Actions (submitted to the worker).
  void open_tooth(const std::string& path);
  void open_session(const std::string& path);
  void save_session(const std::string& path);
  void export_design(const std::string& dir);
  void request_screenshot(const std::string& path);
  void auto_landmarks();
  void generate_abutment();
  /// Asks the engine which too-thick vertices no abutment keeping the minima could fix (U).
  void find_unavoidable();
  /// Turns the undercut view on or off (I): on, the abutment shows through a translucent crown.
  void set_show_undercuts(bool on);
  /// find_undercuts() of the snapshot's abutment along its frame's z, into undercuts_ (not while dragging:
  /// the colours of the last measurement stay until the drag ends).
  void measure_undercuts();
  /// The section's plane (a, b, c, d) keeping a·p + d >= 0, the half away from the camera; nothing when
  /// the section is off or there is no frame yet.
  [[nodiscard]] std::optional<glm::vec4> section_plane() const;
  void undo();
  void redo();
  void undo_to(int position);
  void add_recent(const std::string& path);
  void load_recent();
  void save_recent() const;
  void flip_frame_z();
  void cancel_job();
  void fit_view();
  void set_standard_view(viewer::StandardView v);
  /// The camera once the frame exists: --view (default a 3/4 view from the buccal side).
  void set_initial_view();
  /// --show: the view settings the command line asks for (replacing the workflow's defaults).
  void apply_show_options();
  /// Letters at the landmarks (A–D) and at the axis tips (X, Y, Z), in the 3D view.
  void draw_labels();
  /// --view-only: what the colours and marks mean, in the view's corner.
  void draw_figure_legend();
  void frame_vertex(int vertex);
  [[nodiscard]] viewer::ViewFrame view_frame() const;
  [[nodiscard]] bool busy() const;

  AppState state_;
  Recovery recovery_;  // before worker_: the worker's autosave hook uses it until the worker joins
  SessionWorker worker_;
  viewer::Camera camera_;
  std::unique_ptr<viewer::Renderer> renderer_;
  std::unique_ptr<viewer::GpuMesh> crown_gpu_, abutment_gpu_;
  std::unique_ptr<viewer::OffscreenTarget> offscreen_;  ///< the half-resolution view while moving
  bool software_gl_ = false;                            ///< llvmpipe/softpipe: reduce while moving
  std::vector<glm::vec4> crown_colors_, abutment_colors_;
  Undercuts undercuts_;                     ///< of the snapshot undercuts_serial_ (View > undercuts)
  long long undercuts_serial_ = -1;         ///< -1: not measured
  float opacity_before_undercuts_ = -1.0f;  ///< the crown's opacity the undercut view replaced
  GLFWwindow* window_ = nullptr;
  bool imgui_ready_ = false;
  std::string pending_screenshot_;   ///< written at the end of this frame
  int screenshot_frames_left_ = -1;  ///< --screenshot: frames to render after the design is done
  int exit_code_ = 0;
  bool last_status_offer_ = false;
};

}  // namespace crownlink::app
