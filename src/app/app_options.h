#pragma once
/// @file app_options.h
/// The command line of the `crownlink` program.
#include <optional>
#include <string>
#include <vector>

namespace crownlink::app {

/// What the command line asks for.
struct AppOptions {
  std::string file;             ///< tooth to open (default: the bundled molar)
  std::string landmarks;        ///< --landmarks L.json: SEF seeds for A–D
  bool auto_landmarks = false;  ///< --auto: all four landmarks from the mesh
  std::string session;          ///< --session S: open a saved session instead of a tooth
  std::string params;           ///< --params P.json: design parameters set before designing (as crownlink-cli's)
  std::string screenshot;       ///< --screenshot PNG: design, render, save, exit
  std::string export_dir;       ///< --export-dir DIR: Ctrl+E exports here without asking
  std::string status_file;      ///< --status-file F: the app keeps one line of state here (for scripts)
  std::string stats_file;       ///< --stats F: frame-time statistics written on exit (JSON)
  /// --view occlusal|buccal|lingual|mesial|distal|oblique: the camera once the frame exists (default
  /// oblique: a 3/4 view from the buccal side).
  std::string start_view = "oblique";
  /// --show LIST: what the view shows instead of the workflow's defaults, comma-separated from
  /// kShowItems (e.g. "classes,axes,box,landmarks"). Empty: the defaults (which change with the step).
  std::vector<std::string> show;
  std::string until = "abutment";  ///< --until frame|abutment: how far --screenshot designs the tooth
  bool view_only = false;          ///< --view-only: the 3D view fills the window (no panels), with a legend
  int width = 1280;                ///< --size WxH (window size, screen coordinates)
  int height = 800;
  bool help = false;
};

/// The words --show accepts: colourings (plain, classes, heatmap) and overlays.
inline constexpr const char* kShowItems[] = {"plain",       "classes",   "heatmap", "axes",     "box",
                                             "landmarks",   "labels",    "lattice", "abutment", "wireframe",
                                             "translucent", "undercuts", "section"};

/// Parses argv. Returns nothing and fills `error` for a bad command line.
std::optional<AppOptions> parse_options(int argc, char** argv, std::string& error);

/// The usage text.
const char* usage();

/// The bundled default tooth: CROWNLINK_ASSET_DIR/teeth/molar-16.stl.
std::string default_tooth_path();
/// The bundled tooth library folder: CROWNLINK_ASSET_DIR/teeth.
std::string asset_teeth_dir();

}  // namespace crownlink::app
