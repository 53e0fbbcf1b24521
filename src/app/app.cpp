// The application shell: window, main loop, input, scene rendering, actions.
#include "app.h"

#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/frame/landmarks.h>
#include <crownlink/viewer/colormap.h>
#include <crownlink/viewer/line_geometry.h>
#include <crownlink/viewer/mesh_arrays.h>
#include <crownlink/viewer/offscreen.h>
#include <crownlink/viewer/screenshot.h>

#include "report.h"

#define GLFW_INCLUDE_NONE
#include <GL/glcorearb.h>
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <thread>

namespace crownlink::app {

namespace fs = std::filesystem;

namespace {

App* app_of(GLFWwindow* w) {
  return static_cast<App*>(glfwGetWindowUserPointer(w));
}

void drop_callback(GLFWwindow* w, int count, const char** paths) {
  if (App* a = app_of(w)) a->on_drop(count, paths);
}

void key_callback(GLFWwindow* w, int key, int, int action, int mods) {
  if (App* a = app_of(w)) a->on_key(key, action, mods);
}

void glfw_error(int code, const char* text) {
  std::fprintf(stderr, "crownlink: GLFW error %d: %s\n", code, text);
}

constexpr glm::vec4 kCrownColor{0.93f, 0.90f, 0.82f, 1.0f};
constexpr glm::vec4 kAbutmentColor{0.60f, 0.65f, 0.72f, 1.0f};
constexpr glm::vec4 kSectionAbutmentColor{0.10f, 0.95f, 0.95f, 1.0f};  // the abutment's outline in a section
constexpr glm::vec4 kOcclusalColor{0.97f, 0.78f, 0.45f, 1.0f};
constexpr glm::vec4 kAxialColor{0.58f, 0.76f, 0.96f, 1.0f};
constexpr glm::vec4 kMarginColor{0.62f, 0.62f, 0.62f, 1.0f};
constexpr glm::vec4 kLandmarkColors[4] = {
    {1.00f, 0.30f, 0.25f, 1.0f}, {0.25f, 0.55f, 1.00f, 1.0f}, {0.20f, 0.85f, 0.35f, 1.0f}, {0.95f, 0.80f, 0.15f, 1.0f}};

bool is_mesh_file(const std::string& p) {
  return viewer::FileBrowser::matches(p, {".stl", ".ply", ".obj"});
}

std::string config_dir() {
  if (const char* x = std::getenv("XDG_CONFIG_HOME"); x != nullptr && *x != '\0') return std::string(x) + "/crownlink";
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0') return std::string(h) + "/.config/crownlink";
  return {};
}

double percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return v[lo] * (1.0 - f) + v[hi] * f;
}

}  // namespace

void FrameStats::add(float ms, bool dragging, bool orbiting) {
  recent_ms.push_back(ms);
  while (recent_ms.size() > 240) recent_ms.pop_front();
  if (dragging) drag_frame_ms.push_back(ms);
  if (orbiting && !dragging) orbit_frame_ms.push_back(ms);
  ++frames;
  total_ms += ms;
}

App::App(AppOptions options) {
  state_.options = std::move(options);
  state_.export_dir = state_.options.export_dir;
  load_recent();
  RecoveryOptions ro;
  ro.enabled = state_.options.screenshot.empty();  // scripted screenshots neither autosave nor ask
  recovery_.start(worker_, ro);
}

App::~App() {
  shutdown();
}

bool App::init_window() {
  glfwSetErrorCallback(glfw_error);
  if (glfwInit() == GLFW_FALSE) {
    std::fprintf(stderr, "crownlink: cannot start the window system (no display?)\n");
    return false;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);
  // 4x multisampling, except on a software rasterizer (llvmpipe), where it costs more than it gives.
  int samples = 4;
  if (const char* e = std::getenv("CROWNLINK_MSAA"); e != nullptr && *e != '\0')
    samples = std::clamp(std::atoi(e), 0, 16);
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);  // shown once the final window is chosen
  for (int attempt = 0; attempt < 3 && window_ == nullptr; ++attempt) {
    glfwWindowHint(GLFW_SAMPLES, samples);
    window_ = glfwCreateWindow(state_.options.width, state_.options.height, "CrownLink", nullptr, nullptr);
    if (window_ == nullptr) {
      if (samples == 0) break;
      samples = 0;
      continue;
    }
    glfwMakeContextCurrent(window_);
    const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const std::string name = renderer != nullptr ? renderer : "";
    const bool software = name.find("llvmpipe") != std::string::npos || name.find("softpipe") != std::string::npos;
    software_gl_ = software;
    if (software && samples > 0 && std::getenv("CROWNLINK_MSAA") == nullptr) {
      glfwDestroyWindow(window_);
      window_ = nullptr;
      samples = 0;
    }
  }
  if (window_ == nullptr) {
    std::fprintf(stderr, "crownlink: cannot create an OpenGL 3.3 window\n");
    glfwTerminate();
    return false;
  }
  glfwShowWindow(window_);
  glfwSetWindowUserPointer(window_, this);
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(state_.options.screenshot.empty() ? 1 : 0);
  glfwSetDropCallback(window_, drop_callback);
  glfwSetKeyCallback(window_, key_callback);  // before ImGui, which chains to it
  glfwSetWindowCloseCallback(window_, [](GLFWwindow* w) {
    App* a = app_of(w);
    if (a != nullptr) {
      glfwSetWindowShouldClose(w, GLFW_FALSE);
      a->on_drop(-1, nullptr);  // close request (see on_drop)
    }
  });
  glfwSetWindowSizeLimits(window_, 800, 560, GLFW_DONT_CARE, GLFW_DONT_CARE);

  float sx = 1.0f, sy = 1.0f;
  glfwGetWindowContentScale(window_, &sx, &sy);
  state_.ui_scale = std::clamp(std::max(sx, sy), 1.0f, 4.0f);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // layout is fixed; nothing to persist
  ImGui::StyleColorsDark();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 0.0f;
  style.FrameRounding = 3.0f;
  style.Colors[ImGuiCol_PopupBg].w = 1.0f;  // dialogs opaque over the 3D view
  style.ScaleAllSizes(state_.ui_scale);
  const char* font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  // Latin-1, Greek (Δ), punctuation (—, …), arrows and maths operators (×, ±, ≤, ⊙) used in messages.
  static const ImWchar kGlyphs[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2000, 0x206F, 0x2190, 0x21FF, 0x2200, 0x22FF, 0};
  if (fs::exists(font)) {
    io.Fonts->AddFontFromFileTTF(font, 15.0f * state_.ui_scale, nullptr, kGlyphs);
  } else {
    io.FontGlobalScale = state_.ui_scale;
  }
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ready_ = true;

  renderer_ = std::make_unique<viewer::Renderer>();
  try {
    renderer_->init(viewer::default_shader_dir());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crownlink: %s\n", e.what());
    return false;
  }
  crown_gpu_ = std::make_unique<viewer::GpuMesh>();
  abutment_gpu_ = std::make_unique<viewer::GpuMesh>();
  offscreen_ = std::make_unique<viewer::OffscreenTarget>();
  state_.last_frame = std::chrono::steady_clock::now();
  return true;
}

void App::shutdown() {
  if (window_ == nullptr) return;
  glfwMakeContextCurrent(window_);
  crown_gpu_.reset();
  abutment_gpu_.reset();
  offscreen_.reset();
  renderer_.reset();
  if (imgui_ready_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    imgui_ready_ = false;
  }
  glfwDestroyWindow(window_);
  window_ = nullptr;
  glfwTerminate();
}

void App::on_drop(int count, const char** paths) {
  if (count < 0) {  // window close request
    state_.quit_requested = true;
    return;
  }
  for (int i = 0; i < count; ++i) state_.dropped.emplace_back(paths[i]);
}

void App::on_key(int key, int action, int mods) {
  if (action == GLFW_PRESS ||
      (action == GLFW_REPEAT && (key == GLFW_KEY_LEFT_BRACKET || key == GLFW_KEY_RIGHT_BRACKET))) {
    state_.key_presses.emplace_back(key, mods);
  }
}

bool App::busy() const {
  return worker_.busy();
}

// ---- startup ---------------------------------------------------------------------------------------------

void App::start_initial_jobs() {
  const AppOptions& o = state_.options;
  const bool screenshot = !o.screenshot.empty();
  if (!o.session.empty()) {
    open_session(o.session);
  } else {
    open_tooth(o.file.empty() ? default_tooth_path() : o.file);
  }
  if (!o.params.empty()) {
    const std::string path = o.params;
    worker_.submit(
        "params from " + path, [path](DesignSession& s) { s.set_params(read_params_file(path)); }, false, true);
  }
  if (!o.landmarks.empty()) {
    const std::string path = o.landmarks;
    worker_.submit(
        "landmarks from " + path,
        [path](DesignSession& s) {
          const Landmarks l = read_landmarks(path);
          for (int i = 0; i < 4; ++i) s.set_landmark(static_cast<char>('A' + i), l[i]);
        },
        false, true);
  } else if (o.auto_landmarks || (screenshot && o.session.empty())) {
    auto_landmarks();
  }
  if (screenshot) {
    const bool abutment = o.until == "abutment";
    worker_.submit(
        "design for the screenshot",
        [abutment](DesignSession& s) {
          if (!s.has_tooth()) return;
          if (!s.has_landmarks()) s.auto_landmarks();
          if (abutment && !s.has_abutment()) s.generate_abutment();
        },
        false, true);
    state_.tool = abutment ? Tool::Design : Tool::Navigate;
    state_.view.color = abutment ? ColorMode::Thickness : ColorMode::Regions;
    screenshot_frames_left_ = 4;
  }
  apply_show_options();
}

void App::apply_show_options() {
  const auto& show = state_.options.show;
  if (show.empty()) return;
  auto has = [&show](const char* k) { return std::find(show.begin(), show.end(), k) != show.end(); };
  ViewSettings& v = state_.view;
  v.color = has("heatmap") ? ColorMode::Thickness : has("classes") ? ColorMode::Regions : ColorMode::Plain;
  v.show_frame = has("axes");
  v.show_box = has("box");
  v.show_landmarks = has("landmarks");
  v.show_labels = has("labels");
  v.show_lattice = has("lattice");
  v.show_abutment = has("abutment") || has("undercuts");
  v.show_undercuts = has("undercuts");
  v.section = has("section");
  v.wireframe = has("wireframe");
  v.crown_opacity = has("translucent") || has("undercuts") ? 0.45f : 1.0f;
  state_.colors_dirty = true;
}

void App::set_initial_view() {
  const std::string& v = state_.options.start_view;
  if (v == "occlusal")
    set_standard_view(viewer::StandardView::Occlusal);
  else if (v == "buccal")
    set_standard_view(viewer::StandardView::Buccal);
  else if (v == "lingual")
    set_standard_view(viewer::StandardView::Lingual);
  else if (v == "mesial")
    set_standard_view(viewer::StandardView::Mesial);
  else if (v == "distal")
    set_standard_view(viewer::StandardView::Distal);
  else {
    set_standard_view(viewer::StandardView::Buccal);  // oblique: 3/4 from the buccal side, from above
    camera_.orbit(-50.0f, 45.0f);
  }
  if (state_.options.view_only && !state_.design->crown_positions.empty()) {
    // A figure: centred on the frame's box, with room for the axes beyond the tooth.
    const viewer::Bounds b = viewer::bounds_of(state_.design->crown_positions);
    camera_.fit(view_frame().center, 1.2f * b.radius());
  }
}

void App::flip_frame_z() {
  worker_.submit(
      "flip Z", [](DesignSession& s) { s.flip_frame_z(); }, false, true);
}

void App::cancel_job() {
  if (worker_.cancel())
    state_.toasts.emplace_back("cancelling: the engine finishes its current step, then it is undone");
}

// ---- main loop -------------------------------------------------------------------------------------------

int App::run() {
  if (!init_window()) {
    shutdown();
    return 1;
  }
  start_initial_jobs();
  while (!state_.quit_now) {
    frame();
    if (glfwWindowShouldClose(window_)) break;
  }
  // Queued jobs are dropped when the worker is destroyed; a running one is finished first.
  recovery_.clean_exit();  // a clean quit leaves no recovery file behind
  write_status_file();
  write_stats_file();
  shutdown();
  return exit_code_;
}

void App::frame() {
  // Frame pacing: draw at up to ~60 fps while the user interacts, ~20 fps while the engine works (so
  // that the render thread does not take the cores the engine needs), and only on events when idle.
  const bool interacting = state_.dragging || state_.orbiting || state_.panning || !pending_screenshot_.empty();
  // A dialog or text field open: frames at least every 50 ms, because ImGui 1.86 loses a key that is
  // pressed and released between two frames (a typed Enter or Ctrl+A while the idle loop sleeps).
  const bool dialog = ImGui::GetIO().WantTextInput || state_.browser.is_open() || state_.quit_confirm_open ||
                      !state_.modal_errors.empty();
  const bool working = busy() || screenshot_frames_left_ >= 0 || dialog;
  const double since_last = std::chrono::duration<double>(std::chrono::steady_clock::now() - state_.last_frame).count();
  if (interacting) {
    glfwPollEvents();
    if (since_last < 1.0 / 60.0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / 60.0 - since_last));
    }
  } else if (working) {
    glfwWaitEventsTimeout(std::max(0.0, 0.05 - since_last));
  } else {
    glfwWaitEventsTimeout(0.25);
  }
  const auto now = std::chrono::steady_clock::now();
  const float ms = std::chrono::duration<float, std::milli>(now - state_.last_frame).count();
  state_.last_frame = now;
  state_.stats.add(ms, state_.dragging, state_.orbiting || state_.panning);

  sync_snapshot();
  for (auto& m : recovery_.take_messages()) state_.toasts.push_back(std::move(m));

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  layout();
  handle_shortcuts();
  handle_input();
  draw_ui();
  ImGui::Render();

  render_scene();
  clear_panel_backgrounds();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

  // --screenshot: once the design is done and on screen, render a few more frames, then save.
  if (screenshot_frames_left_ >= 0 && !busy() && state_.design->serial == state_.uploaded_serial &&
      state_.camera_fitted) {
    if (screenshot_frames_left_ == 0) {
      pending_screenshot_ = state_.options.screenshot;
      screenshot_frames_left_ = -1;
      state_.quit_now = true;
    } else {
      --screenshot_frames_left_;
    }
  }
  if (!pending_screenshot_.empty()) {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    std::string error;
    if (viewer::save_framebuffer_png(pending_screenshot_, fw, fh, &error)) {
      state_.last_screenshot = pending_screenshot_;
      state_.toasts.push_back("screenshot saved: " + pending_screenshot_);
      if (!state_.options.screenshot.empty() && state_.quit_now) {
        std::printf("crownlink: wrote %s (%dx%d)\n", pending_screenshot_.c_str(), fw, fh);
      }
    } else {
      state_.modal_errors.push_back({"screenshot", error, true});
      if (state_.quit_now) {
        std::fprintf(stderr, "crownlink: %s\n", error.c_str());
        exit_code_ = 1;
      }
    }
    pending_screenshot_.clear();
  }
  glfwSwapBuffers(window_);
  write_status_file();
}

void App::clear_panel_backgrounds() {
  // The docked panels (workflow, thickness, status bar) are drawn without a window background; their
  // area, everything around the 3D view below the menu bar, is cleared here instead. A scissored clear
  // is a memset even on a software rasterizer, where ImGui's textured, blended background quads over a
  // third of the window cost several milliseconds per frame.
  if (state_.options.view_only) return;
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  const ImVec4 bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
  const int view_top = fh - state_.view_y;  // GL coordinates (origin bottom-left)
  const int view_bottom = fh - (state_.view_y + state_.view_h);
  const int rects[3][4] = {
      {0, 0, state_.view_x, view_top},                                                   // left panel
      {state_.view_x + state_.view_w, 0, fw - state_.view_x - state_.view_w, view_top},  // right panel
      {state_.view_x, 0, state_.view_w, view_bottom},                                    // status bar
  };
  glEnable(GL_SCISSOR_TEST);
  glClearColor(bg.x, bg.y, bg.z, 1.0f);
  for (const auto& r : rects) {
    if (r[2] <= 0 || r[3] <= 0) continue;
    glScissor(r[0], r[1], r[2], r[3]);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  glDisable(GL_SCISSOR_TEST);
}

void App::sync_snapshot() {
  for (auto& e : worker_.take_errors()) {
    std::fprintf(stderr, "crownlink: %s: %s\n", e.label.c_str(), e.message.c_str());
    if (!state_.options.screenshot.empty()) {
      const bool input =
          e.label.rfind("open", 0) == 0 || e.label.rfind("landmarks", 0) == 0 || e.label.rfind("params", 0) == 0;
      exit_code_ = input ? 2 : 1;  // a file the user gave is bad: as the CLI's exit 2
      state_.quit_now = true;
      screenshot_frames_left_ = -1;
    }
    if (e.modal) {
      state_.modal_errors.push_back(std::move(e));
    } else {
      state_.toasts.push_back(e.label + ": " + e.message);
    }
  }
  while (state_.toasts.size() > 6) state_.toasts.pop_front();

  auto snap = worker_.snapshot();
  if (!state_.design || snap->serial != state_.design->serial) {
    const bool had_abutment = state_.design && state_.design->has_abutment;
    const bool had_frame = state_.design && state_.design->has_frame;
    const bool new_topology = !state_.design || snap->topology_serial != state_.design->topology_serial;
    state_.design = snap;
    if (!state_.param_edit_valid || new_topology) {
      state_.param_edit = snap->params;
      state_.param_edit_valid = true;
    }
    const bool fixed_view = !state_.options.show.empty();  // --show: the command line decides what shows
    if (snap->has_abutment && !had_abutment) {
      state_.fold_early_steps = true;
      if (!fixed_view) {
        state_.view.color = ColorMode::Thickness;
        state_.view.show_landmarks = false;  // the design view without the picking marks (View > Landmarks)
      }
    }
    if (!fixed_view && snap->has_frame && !had_frame && !snap->has_abutment) state_.view.color = ColorMode::Regions;
    if (!snap->has_frame && state_.view.color != ColorMode::Plain) state_.view.color = ColorMode::Plain;
    if (fixed_view && snap->has_frame && !had_frame) apply_show_options();
    // First frame of this tooth: turn to the initial view (a 3/4 view from the buccal side).
    if (snap->has_frame && !had_frame && state_.camera_fitted) set_initial_view();
    if (new_topology) {
      state_.camera_fitted = false;
      if (!fixed_view) state_.view.show_landmarks = !snap->has_abutment;
    }
  }
  const DesignSnapshot& d = *state_.design;
  if (d.serial == state_.uploaded_serial) return;
  if (!d.has_tooth || !d.indices) {
    state_.uploaded_serial = d.serial;
    return;
  }
  if (d.topology_serial != state_.uploaded_topology) {
    viewer::MeshArrays a;
    a.positions = d.crown_positions;
    a.normals = d.crown_normals;
    a.indices = *d.indices;
    a.colors.assign(a.positions.size(), kCrownColor);
    crown_gpu_->upload(a);
    state_.uploaded_topology = d.topology_serial;
    abutment_gpu_ = std::make_unique<viewer::GpuMesh>();
  } else {
    crown_gpu_->update_geometry(d.crown_positions, d.crown_normals);
  }
  if (!d.abutment_positions.empty()) {
    if (abutment_gpu_->empty() || abutment_gpu_->vertex_count() != static_cast<int>(d.abutment_positions.size())) {
      viewer::MeshArrays a;
      a.positions = d.abutment_positions;
      a.normals = d.abutment_normals;
      a.indices = *d.indices;
      a.colors.assign(a.positions.size(), kAbutmentColor);
      abutment_gpu_->upload(a);
    } else {
      abutment_gpu_->update_geometry(d.abutment_positions, d.abutment_normals);
    }
  } else if (!abutment_gpu_->empty()) {
    abutment_gpu_ = std::make_unique<viewer::GpuMesh>();
  }
  state_.uploaded_serial = d.serial;
  state_.colors_dirty = true;
  if (!state_.camera_fitted) {
    fit_view();
    state_.camera_fitted = true;
    if (d.has_frame) set_initial_view();
  }
}

void App::update_colors() {
  const DesignSnapshot& d = *state_.design;
  const std::size_t n = d.crown_positions.size();
  crown_colors_.assign(n, kCrownColor);
  const bool have_labels = d.occlusal.size() == n && d.margin.size() == n;
  if (state_.view.color == ColorMode::Regions && have_labels) {
    for (std::size_t i = 0; i < n; ++i) {
      crown_colors_[i] = d.margin[i] == 1 ? kMarginColor : (d.occlusal[i] ? kOcclusalColor : kAxialColor);
    }
  } else if (state_.view.color == ColorMode::Thickness && have_labels && d.thickness.size() == n) {
    const ThicknessRanges& r = d.params.ranges;
    for (std::size_t i = 0; i < n; ++i) {
      const ThicknessRange& range = d.occlusal[i] ? r.occlusal : r.axial;
      glm::vec3 c = viewer::range_color(d.thickness[i], static_cast<float>(range.lo), static_cast<float>(range.hi));
      if (d.margin[i]) c = glm::mix(c, glm::vec3(kMarginColor), 0.65f);  // a band, not held to the range
      crown_colors_[i] = glm::vec4(c, 1.0f);
    }
  }
  crown_gpu_->update_colors(crown_colors_);
  const std::size_t na = d.abutment_positions.size();
  if (!abutment_gpu_->empty() && abutment_gpu_->vertex_count() == static_cast<int>(na)) {
    abutment_colors_.assign(na, kAbutmentColor);
    if (state_.view.show_undercuts && d.has_frame) {
      if (undercuts_serial_ != d.serial && !d.dragging) measure_undercuts();
      if (undercuts_.depth.size() == na) {
        for (std::size_t i = 0; i < na; ++i)
          if (undercuts_.depth[i] > 0.0)
            abutment_colors_[i] = glm::vec4(viewer::undercut_color(static_cast<float>(undercuts_.depth[i])), 1.0f);
      }
    }
    abutment_gpu_->update_colors(abutment_colors_);
  }
  state_.colors_dirty = false;
}

void App::measure_undercuts() {
  const DesignSnapshot& d = *state_.design;
  TriMesh abutment;
  abutment.vertices.reserve(d.abutment_positions.size());
  for (const glm::vec3& p : d.abutment_positions) abutment.vertices.emplace_back(p.x, p.y, p.z);
  const std::vector<std::uint32_t>& idx = *d.indices;
  abutment.faces.reserve(idx.size() / 3);
  for (std::size_t k = 0; k + 2 < idx.size(); k += 3)
    abutment.faces.push_back({static_cast<int>(idx[k]), static_cast<int>(idx[k + 1]), static_cast<int>(idx[k + 2])});
  try {
    undercuts_ = find_undercuts(abutment, d.frame.z);
  } catch (const Error& e) {
    undercuts_ = Undercuts{};
    state_.toasts.push_back(std::string("undercuts: ") + e.what());
  }
  undercuts_serial_ = d.serial;
}

std::optional<glm::vec4> App::section_plane() const {
  const DesignSnapshot& d = *state_.design;
  if (!state_.view.section || !d.has_frame) return std::nullopt;
  const glm::vec3 axis = viewer::to_glm(state_.view.section_axis == 0 ? d.frame.x : d.frame.y);
  const glm::vec3 point = viewer::to_glm(d.frame.origin) + state_.view.section_offset * axis;
  // Keep the half the camera looks into: its side of the plane along the view direction.
  const glm::vec3 keep = glm::dot(axis, camera_.forward()) >= 0.0f ? axis : -axis;
  return glm::vec4(keep, -glm::dot(keep, point));
}

void App::set_show_undercuts(bool on) {
  ViewSettings& v = state_.view;
  if (on == v.show_undercuts) return;
  v.show_undercuts = on;
  if (on) {
    v.show_abutment = true;
    if (v.crown_opacity > 0.99f) {  // an opaque crown would hide what the view is for
      opacity_before_undercuts_ = v.crown_opacity;
      v.crown_opacity = 0.45f;
    }
  } else if (opacity_before_undercuts_ > 0.0f) {
    v.crown_opacity = opacity_before_undercuts_;
    opacity_before_undercuts_ = -1.0f;
  }
  state_.colors_dirty = true;
}

// ---- input -----------------------------------------------------------------------------------------------

void App::handle_shortcuts() {
  std::vector<std::pair<int, int>> keys;
  keys.swap(state_.key_presses);
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput || state_.browser.is_open()) return;
  for (const auto& [key, mods] : keys) handle_key(key, (mods & GLFW_MOD_CONTROL) != 0, (mods & GLFW_MOD_SHIFT) != 0);
}

void App::handle_key(int key, bool ctrl, bool shift) {
  auto pressed = [key](int k) { return key == k; };
  const DesignSnapshot& d = *state_.design;
  if (pressed(GLFW_KEY_F1)) state_.show_help = true;
  if (recovery_.offer_open()) {  // the restore dialog: Enter restores, Esc discards
    if (pressed(GLFW_KEY_ENTER) || pressed(GLFW_KEY_KP_ENTER)) apply_recovery(RecoveryChoice::Restore);
    if (pressed(GLFW_KEY_ESCAPE)) apply_recovery(RecoveryChoice::Discard);
    return;
  }
  if (!state_.modal_errors.empty()) {  // Enter or Esc dismisses the error on screen
    if (pressed(GLFW_KEY_ENTER) || pressed(GLFW_KEY_KP_ENTER) || pressed(GLFW_KEY_ESCAPE))
      state_.modal_errors.pop_front();
    return;
  }

  if (state_.quit_confirm_open) {
    if (ctrl && pressed(GLFW_KEY_Q)) state_.quit_now = true;  // second Ctrl+Q: quit without saving
    // Esc answers Cancel. Read from the key callback: ImGui's key state can lose a press and release
    // that arrive within one frame (the idle loop sleeps up to 0.25 s between frames).
    if (pressed(GLFW_KEY_ESCAPE)) state_.quit_cancel = true;
    return;
  }
  if (ctrl && pressed(GLFW_KEY_Z) && !shift) undo();
  if ((ctrl && shift && pressed(GLFW_KEY_Z)) || (ctrl && pressed(GLFW_KEY_Y))) redo();
  if (ctrl && shift && pressed(GLFW_KEY_O))
    ask_open_session();
  else if (ctrl && pressed(GLFW_KEY_O))
    ask_open_tooth();
  if (ctrl && pressed(GLFW_KEY_S)) {
    if (shift)
      ask_save_session();
    else
      save_session_or_ask();
  }
  if (ctrl && pressed(GLFW_KEY_E)) export_or_ask();
  if (ctrl && pressed(GLFW_KEY_Q)) state_.quit_requested = true;
  if (pressed(GLFW_KEY_F12)) {
    const std::string dir = state_.export_dir.empty() ? std::string(".") : state_.export_dir;
    std::error_code ec;
    fs::create_directories(dir, ec);
    request_screenshot(dir + "/crownlink-screenshot-" + std::to_string(++state_.screenshot_count) + ".png");
  }
  if (ctrl) return;
  if (pressed(GLFW_KEY_ESCAPE) && !state_.dragging && worker_.can_cancel()) {
    cancel_job();
  } else if (pressed(GLFW_KEY_ESCAPE)) {
    if (state_.dragging) {
      worker_.submit(
          "cancel drag", [](DesignSession& s) { s.cancel_drag(); }, false, false);
      state_.dragging = false;
    } else {
      state_.tool = Tool::Navigate;
    }
  }
  if (pressed(GLFW_KEY_F)) fit_view();
  if (pressed(GLFW_KEY_P)) {
    state_.view.projection = state_.view.projection == viewer::Projection::Perspective
                                 ? viewer::Projection::Orthographic
                                 : viewer::Projection::Perspective;
  }
  if (pressed(GLFW_KEY_W)) state_.view.wireframe = !state_.view.wireframe;
  if (pressed(GLFW_KEY_T)) state_.view.crown_opacity = state_.view.crown_opacity > 0.99f ? 0.45f : 1.0f;
  if (pressed(GLFW_KEY_I) && d.has_abutment) set_show_undercuts(!state_.view.show_undercuts);
  if (pressed(GLFW_KEY_C) && d.has_frame) state_.view.section = !state_.view.section;
  if (pressed(GLFW_KEY_H)) {
    state_.view.color = state_.view.color == ColorMode::Thickness ? ColorMode::Plain : ColorMode::Thickness;
    state_.colors_dirty = true;
  }
  if (pressed(GLFW_KEY_R)) {
    state_.view.color = state_.view.color == ColorMode::Regions ? ColorMode::Plain : ColorMode::Regions;
    state_.colors_dirty = true;
  }
  if (pressed(GLFW_KEY_L)) state_.view.show_lattice = !state_.view.show_lattice;
  if (pressed(GLFW_KEY_1)) set_standard_view(viewer::StandardView::Occlusal);
  if (pressed(GLFW_KEY_2)) set_standard_view(viewer::StandardView::Buccal);
  if (pressed(GLFW_KEY_3)) set_standard_view(viewer::StandardView::Lingual);
  if (pressed(GLFW_KEY_4)) set_standard_view(viewer::StandardView::Mesial);
  if (pressed(GLFW_KEY_5)) set_standard_view(viewer::StandardView::Distal);
  if (pressed(GLFW_KEY_A) && d.has_tooth) auto_landmarks();
  if (pressed(GLFW_KEY_G) && d.has_landmarks) generate_abutment();
  if (pressed(GLFW_KEY_U) && d.has_abutment && !d.dragging && !d.report.all_in_range && !d.forced) find_unavoidable();
  if (pressed(GLFW_KEY_D) && d.has_abutment) state_.tool = state_.tool == Tool::Design ? Tool::Navigate : Tool::Design;
  if (pressed(GLFW_KEY_N)) state_.tool = Tool::Navigate;
  if (pressed(GLFW_KEY_LEFT_BRACKET)) state_.brush_radius = std::max(0.0f, state_.brush_radius - 0.25f);
  if (pressed(GLFW_KEY_RIGHT_BRACKET)) state_.brush_radius = std::min(5.0f, state_.brush_radius + 0.25f);
}

void App::handle_input() {
  ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplayFramebufferScale.x > 0 ? io.DisplayFramebufferScale.x : 1.0f;
  const float sy = io.DisplayFramebufferScale.y > 0 ? io.DisplayFramebufferScale.y : 1.0f;
  const glm::vec2 m(io.MousePos.x * sx - static_cast<float>(state_.view_x),
                    io.MousePos.y * sy - static_cast<float>(state_.view_y));
  const glm::vec2 delta_fb(io.MouseDelta.x * sx, io.MouseDelta.y * sy);
  const bool valid_mouse = io.MousePos.x > -1e6f && io.MousePos.y > -1e6f;
  state_.last_mouse = state_.mouse;
  state_.mouse = m;
  const bool scripted = !state_.options.screenshot.empty();  // the pointer of a headless run means nothing
  state_.mouse_in_view = !scripted && valid_mouse && !io.WantCaptureMouse && m.x >= 0 && m.y >= 0 &&
                         m.x < static_cast<float>(state_.view_w) && m.y < static_cast<float>(state_.view_h);
  const DesignSnapshot& d = *state_.design;
  const bool have_crown = d.has_tooth && d.indices && !d.crown_positions.empty();

  // Hover pick (the surface under the cursor, its thickness).
  state_.hover.reset();
  state_.hover_valid = false;
  if (state_.mouse_in_view && have_crown && !state_.orbiting && !state_.panning) {
    const viewer::Ray ray = camera_.ray_from_pixel(m.x, m.y);
    state_.hover = viewer::pick_mesh(ray, d.crown_positions, *d.indices, section_plane());
    if (state_.hover && d.thickness.size() == d.crown_positions.size()) {
      state_.hover_thickness = viewer::interpolate_at(*state_.hover, d.thickness, *d.indices);
      state_.hover_valid = std::isfinite(state_.hover_thickness);
    }
  }

  // Presses.
  if (state_.mouse_in_view && ImGui::IsMouseClicked(0)) {
    if (state_.tool == Tool::Design && state_.hover && d.has_abutment && !state_.dragging) {
      const int v = state_.hover->nearest_vertex;
      state_.dragging = true;
      state_.drag_vertex = v;
      state_.drag_anchor = d.crown_positions[static_cast<std::size_t>(v)];
      state_.drag_offset = glm::vec3(0.0f);
      state_.drag_press = m;
      state_.drag_wpp = camera_.world_per_pixel_at(state_.drag_anchor);
      const double radius = state_.brush_radius;
      worker_.submit(
          "drag", [v, radius](DesignSession& s) { s.begin_drag(v, radius); }, false, false);
    } else if (state_.tool == Tool::PickLandmark && state_.hover) {
      const int idx = state_.pick_index;
      const char id = static_cast<char>('A' + idx);
      const glm::vec3 p = state_.hover->point;
      const Vec3 seed(p.x, p.y, p.z);
      worker_.submit(
          std::string("pick ") + id, [id, seed](DesignSession& s) { s.set_landmark(id, seed); }, false, true);
      // Next landmark still missing, else back to navigation.
      int next = -1;
      for (int k = 1; k <= 4; ++k) {
        const int j = (idx + k) % 4;
        if (j != idx && !d.landmarks[static_cast<std::size_t>(j)]) {
          next = j;
          break;
        }
      }
      if (next >= 0) {
        state_.pick_index = next;
      } else {
        state_.tool = Tool::Navigate;
      }
    } else {
      state_.orbiting = true;
    }
  }
  if (state_.mouse_in_view && (ImGui::IsMouseClicked(1) || ImGui::IsMouseClicked(2))) state_.panning = true;

  // Drags.
  if (state_.orbiting) {
    if (io.MouseDown[0]) {
      camera_.orbit(io.MouseDelta.x, io.MouseDelta.y);
    } else {
      state_.orbiting = false;
    }
  }
  if (state_.panning) {
    if (io.MouseDown[1] || io.MouseDown[2]) {
      camera_.pan(delta_fb.x, delta_fb.y);
    } else {
      state_.panning = false;
    }
  }
  if (state_.dragging) {
    if (io.MouseDown[0]) {
      if (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f) {
        const glm::vec2 dp = m - state_.drag_press;
        const glm::vec3 w = (dp.x * camera_.right() - dp.y * camera_.up()) * state_.drag_wpp;
        state_.drag_offset = w;
        worker_.submit_drag_update(Vec3(w.x, w.y, w.z));
      }
    } else {
      worker_.submit(
          "drag", [](DesignSession& s) { s.end_drag(); }, false, false, true);  // the loop: cancellable
      state_.dragging = false;
    }
  }
  if (state_.mouse_in_view && io.MouseWheel != 0.0f && !state_.dragging) {
    camera_.zoom_at(m.x, m.y, viewer::Camera::wheel_factor(io.MouseWheel));
  }

  // Dropped files: the first mesh opens as a tooth, a .json as a session.
  if (!state_.dropped.empty()) {
    for (const auto& p : state_.dropped) {
      if (is_mesh_file(p)) {
        open_tooth(p);
        break;
      }
      if (viewer::FileBrowser::matches(p, {".json"})) {
        open_session(p);
        break;
      }
      state_.modal_errors.push_back({"open " + p, p + ": not a tooth (.stl, .ply, .obj) or a session (.json)", true});
    }
    state_.dropped.clear();
  }
}

// ---- scene -----------------------------------------------------------------------------------------------

void App::layout() {
  ImGuiIO& io = ImGui::GetIO();
  const float s = state_.ui_scale;
  const bool panels = !state_.options.view_only;
  const float menu_h = panels ? ImGui::GetFrameHeight() : 0.0f;
  const float status_h = panels ? ImGui::GetFrameHeight() + 6.0f * s : 0.0f;
  const float left_w = panels ? 340.0f * s : 0.0f;
  const float right_w = panels ? 380.0f * s : 0.0f;
  const float sx = io.DisplayFramebufferScale.x > 0 ? io.DisplayFramebufferScale.x : 1.0f;
  const float sy = io.DisplayFramebufferScale.y > 0 ? io.DisplayFramebufferScale.y : 1.0f;
  const float x0 = left_w, y0 = menu_h, x1 = std::max(x0 + 100.0f, io.DisplaySize.x - right_w);
  const float y1 = std::max(y0 + 100.0f, io.DisplaySize.y - status_h);
  state_.view_x = static_cast<int>(std::lround(x0 * sx));
  state_.view_y = static_cast<int>(std::lround(y0 * sy));
  state_.view_w = std::max(1, static_cast<int>(std::lround((x1 - x0) * sx)));
  state_.view_h = std::max(1, static_cast<int>(std::lround((y1 - y0) * sy)));
  camera_.set_viewport(state_.view_w, state_.view_h);
  camera_.set_projection(state_.view.projection);
}

void App::render_scene() {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  const int gl_y = fh - (state_.view_y + state_.view_h);
  // On a software rasterizer, while the camera or a drag moves, the 3D view is drawn at half resolution
  // and scaled up (a quarter of the fragments); a still view, and every screenshot, at full resolution.
  const bool moving = state_.orbiting || state_.panning || state_.dragging;
  const bool reduced = software_gl_ && moving && pending_screenshot_.empty() && screenshot_frames_left_ < 0 &&
                       std::getenv("CROWNLINK_FULL_RES") == nullptr;
  const int w = state_.view_w, h = state_.view_h;
  if (reduced && offscreen_ && offscreen_->bind(std::max(1, w / 2), std::max(1, h / 2))) {
    camera_.set_viewport(offscreen_->width(), offscreen_->height());
    draw_scene(0, 0, 0.5f);
    camera_.set_viewport(w, h);
    glClearColor(0.16f, 0.17f, 0.20f, 1.0f);
    offscreen_->blit_to_window(state_.view_x, gl_y, w, h);
    glClear(GL_DEPTH_BUFFER_BIT);
    glViewport(state_.view_x, gl_y, w, h);
    return;
  }
  draw_scene(state_.view_x, gl_y, 1.0f);
}

void App::draw_scene(int x, int y, float px) {
  renderer_->begin_frame(camera_, glm::vec4(0.16f, 0.17f, 0.20f, 1.0f), x, y);
  const DesignSnapshot& d = *state_.design;
  if (!d.has_tooth || crown_gpu_->empty()) return;
  if (state_.colors_dirty) update_colors();

  const std::optional<glm::vec4> section = section_plane();
  viewer::MeshStyle ab_style;
  ab_style.wireframe = state_.view.wireframe;
  ab_style.clip_plane = section;
  viewer::MeshStyle crown_style;
  crown_style.clip_plane = section;
  const bool abutment = state_.view.show_abutment && !abutment_gpu_->empty();
  crown_style.opacity = abutment ? state_.view.crown_opacity : 1.0f;
  crown_style.wireframe = state_.view.wireframe;
  if (crown_style.opacity >= 0.999f) {
    // Opaque crown first: the abutment inside it then fails the depth test early (less fill work).
    if (state_.view.show_crown) renderer_->draw_mesh(*crown_gpu_, crown_style);
    if (abutment) renderer_->draw_mesh(*abutment_gpu_, ab_style);
  } else {
    // Translucent crown: blended over the abutment, which must be drawn first.
    if (abutment) renderer_->draw_mesh(*abutment_gpu_, ab_style);
    if (state_.view.show_crown) renderer_->draw_mesh(*crown_gpu_, crown_style);
  }

  std::vector<viewer::LineVertex> lines;
  if (d.has_frame) {
    viewer::FrameAxes f{viewer::to_glm(d.frame.origin), viewer::to_glm(d.frame.x), viewer::to_glm(d.frame.y),
                        viewer::to_glm(d.frame.z)};
    const glm::vec3 ext = viewer::to_glm(d.box.extent());
    if (state_.view.show_frame) viewer::append_axes(lines, f, 0.6f * std::max({ext.x, ext.y, ext.z}));
    if (state_.view.show_box) {
      viewer::append_box(lines, f, viewer::to_glm(d.box.min), viewer::to_glm(d.box.max), {1.0f, 1.0f, 0.6f, 0.8f});
    }
    if (state_.view.show_lattice && !d.lattice_points.empty()) {
      std::vector<viewer::LineVertex> lat;
      viewer::append_lattice(lat, d.lattice_points, d.lattice_cells[0], d.lattice_cells[1], d.lattice_cells[2],
                             {0.75f, 0.55f, 1.0f, 0.35f});
      renderer_->draw_lines(lat, 1.0f, false);
    }
  }
  if (!lines.empty()) renderer_->draw_lines(lines, std::max(1.0f, 2.5f * px), false);
  if (section) {
    // The cut outlined: nothing lies in front of the plane (it is cut away), so no depth test.
    const glm::vec3 n(*section);
    const glm::vec3 point = -section->w * n;  // a point of the plane (n is unit)
    std::vector<viewer::LineVertex> cut;
    if (state_.view.show_crown) {
      viewer::append_plane_section(cut, d.crown_positions, *d.indices, point, n, crown_colors_, kCrownColor);
    }
    if (state_.view.show_abutment && !d.abutment_positions.empty()) {
      viewer::append_plane_section(cut, d.abutment_positions, *d.indices, point, n, {}, kSectionAbutmentColor);
    }
    if (!cut.empty()) renderer_->draw_lines(cut, std::max(1.0f, 3.0f * px * state_.ui_scale), false);
  }

  // Landmarks: the click (seed), the SEF pick, the line between and the 2 mm search circle.
  if (state_.view.show_landmarks || state_.tool == Tool::PickLandmark) {
    std::vector<viewer::LineVertex> seeds, pts, rings;
    for (int i = 0; i < 4; ++i) {
      const auto& lm = d.landmarks[static_cast<std::size_t>(i)];
      if (!lm) continue;
      const glm::vec3 seed = viewer::to_glm(lm->seed);
      const glm::vec3 pick = viewer::to_glm(lm->point);
      const glm::vec4 c = kLandmarkColors[i];
      pts.push_back({pick, c});
      seeds.push_back({seed, glm::vec4(1.0f, 1.0f, 1.0f, 0.9f)});
      viewer::append_segment(rings, seed, pick, glm::vec4(1.0f, 1.0f, 1.0f, 0.8f));
      // The SEF search circle around the seed, in the plane facing the camera.
      const glm::vec3 u = camera_.right(), v = camera_.up();
      const int seg = 48;
      for (int k = 0; k < seg; ++k) {
        const float a0 = 6.2831853f * static_cast<float>(k) / seg, a1 = 6.2831853f * static_cast<float>(k + 1) / seg;
        viewer::append_segment(rings, seed + 2.0f * (std::cos(a0) * u + std::sin(a0) * v),
                               seed + 2.0f * (std::cos(a1) * u + std::sin(a1) * v), glm::vec4(c.r, c.g, c.b, 0.6f));
      }
    }
    // A figure (--view-only) shows the picks alone, without the picking aids.
    if (!rings.empty() && !state_.options.view_only) renderer_->draw_lines(rings, 1.5f, false);
    // The click (white, small) under the SEF pick (the landmark's colour), so a pick on the click shows.
    if (!seeds.empty() && !state_.options.view_only) renderer_->draw_points(seeds, 8.0f * state_.ui_scale * px, false);
    if (!pts.empty()) renderer_->draw_points(pts, 12.0f * state_.ui_scale * px, false);
  }

  // The brush circle under the cursor / around the drag.
  if (state_.tool == Tool::Design && d.has_abutment) {
    glm::vec3 at{0.0f};
    bool show = false;
    if (state_.dragging && state_.drag_vertex >= 0 &&
        static_cast<std::size_t>(state_.drag_vertex) < d.crown_positions.size()) {
      at = d.crown_positions[static_cast<std::size_t>(state_.drag_vertex)];
      show = true;
      std::vector<viewer::LineVertex> p{{at, {1.0f, 1.0f, 1.0f, 1.0f}}};
      renderer_->draw_points(p, 9.0f * state_.ui_scale * px, false);
    } else if (state_.hover) {
      at = state_.hover->point;
      show = true;
    }
    if (show) {
      const glm::vec3 at_px = camera_.project(at);  // in the pixels being drawn (px of the view's)
      const float wpp = camera_.world_per_pixel_at(at);
      const float r = state_.brush_radius > 0.0f ? state_.brush_radius / wpp : 6.0f * state_.ui_scale * px;
      const glm::vec2 c = state_.dragging ? glm::vec2(state_.mouse) * px : glm::vec2(at_px.x, at_px.y);
      renderer_->draw_screen_circle(c, r, {1.0f, 1.0f, 1.0f, 0.85f}, 1.5f);
    }
  } else if (state_.tool == Tool::PickLandmark && state_.hover) {
    const float wpp = camera_.world_per_pixel_at(state_.hover->point);
    const glm::vec4 c = kLandmarkColors[state_.pick_index];
    renderer_->draw_screen_circle(state_.mouse * px, 2.0f / wpp, c, 1.5f);
  }
}

// ---- camera helpers --------------------------------------------------------------------------------------

viewer::ViewFrame App::view_frame() const {
  viewer::ViewFrame vf;
  const DesignSnapshot& d = *state_.design;
  if (!d.has_frame) {
    const viewer::Bounds b = viewer::bounds_of(d.crown_positions);
    vf.center = b.center();
    return vf;
  }
  vf.center = viewer::to_glm(d.frame.to_world(0.5 * (d.box.min + d.box.max)));
  vf.occlusal = viewer::to_glm(d.frame.z);
  vf.lingual = viewer::to_glm(d.frame.x);  // X runs from A (buccal) to B (lingual)
  glm::vec3 distal = viewer::to_glm(d.frame.y);
  // Y = Z × X points from mesial to distal unless Z was flipped: decide by where C (mesial) lies.
  if (d.landmarks[2] && d.landmarks[3]) {
    const Vec3 cd = d.landmarks[3]->point - d.landmarks[2]->point;
    if (cd.dot(d.frame.y) < 0.0) distal = -distal;
  }
  vf.distal = distal;
  return vf;
}

void App::fit_view() {
  const DesignSnapshot& d = *state_.design;
  if (d.crown_positions.empty()) return;
  const viewer::Bounds b = viewer::bounds_of(d.crown_positions);
  camera_.fit(b.center(), b.radius());
}

void App::set_standard_view(viewer::StandardView v) {
  if (!state_.design->has_tooth) return;
  camera_.set_standard_view(v, view_frame());
}

void App::frame_vertex(int vertex) {
  const DesignSnapshot& d = *state_.design;
  if (vertex < 0 || static_cast<std::size_t>(vertex) >= d.crown_positions.size()) return;
  const glm::vec3 p = d.crown_positions[static_cast<std::size_t>(vertex)];
  const glm::vec3 n = d.crown_normals[static_cast<std::size_t>(vertex)];
  // Look at the vertex along its normal, from close by.
  viewer::ViewFrame vf = view_frame();
  glm::vec3 up = std::abs(glm::dot(n, vf.occlusal)) > 0.9f ? vf.lingual : vf.occlusal;
  up = glm::normalize(up - glm::dot(up, n) * n);
  const glm::vec3 right = glm::normalize(glm::cross(up, n));
  const glm::quat q = glm::quat_cast(glm::mat3(right, up, n));
  const float keep_radius = camera_.scene_radius();
  camera_.set_pose(p, 0.45f * camera_.distance(), q);
  camera_.set_scene_radius(keep_radius);
}

// ---- actions ---------------------------------------------------------------------------------------------

void App::ask_open_tooth() {
  std::vector<fs::path> pinned;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(asset_teeth_dir(), ec)) {
    if (is_mesh_file(e.path().string())) pinned.push_back(e.path());
  }
  std::sort(pinned.begin(), pinned.end());
  state_.browser.set_pinned("Bundled tooth library", pinned);
  state_.browser.purpose = static_cast<int>(DialogPurpose::OpenTooth);
  state_.browser.open("Open tooth", viewer::FileBrowser::Mode::OpenFile, {".stl", ".ply", ".obj"}, asset_teeth_dir());
}

void App::ask_open_session() {
  state_.browser.set_pinned("", {});
  state_.browser.purpose = static_cast<int>(DialogPurpose::OpenSession);
  state_.browser.open("Open session", viewer::FileBrowser::Mode::OpenFile, {".json"},
                      state_.session_path.empty() ? fs::current_path() : fs::path(state_.session_path).parent_path());
}

void App::ask_save_session() {
  state_.browser.purpose = static_cast<int>(DialogPurpose::SaveSession);
  state_.browser.open("Save session", viewer::FileBrowser::Mode::SaveFile, {".json"}, fs::current_path(),
                      "design.session.json");
}

void App::ask_export_folder() {
  state_.browser.purpose = static_cast<int>(DialogPurpose::ExportDir);
  state_.browser.open("Export to folder", viewer::FileBrowser::Mode::SelectFolder, {}, fs::current_path());
}

void App::save_session_or_ask() {
  if (!state_.session_path.empty())
    save_session(state_.session_path);
  else
    ask_save_session();
}

void App::export_or_ask() {
  if (!state_.export_dir.empty())
    export_design(state_.export_dir);
  else
    ask_export_folder();
}

void App::open_tooth(const std::string& path) {
  worker_.submit(
      "open " + path, [path](DesignSession& s) { s.load_tooth(path); }, true, true);
  state_.session_path.clear();
  state_.tool = Tool::Navigate;
  state_.last_exports.clear();
  add_recent(path);
}

void App::open_session(const std::string& path) {
  worker_.submit(
      "open session " + path, [path](DesignSession& s) { s.load(path); }, true, true);
  state_.session_path = path;
  state_.tool = Tool::Navigate;
  add_recent(path);
}

void App::save_session(const std::string& path) {
  worker_.submit(
      "save session " + path, [path](DesignSession& s) { s.save(path); }, false, true);
  state_.session_path = path;
  add_recent(path);
}

void App::export_design(const std::string& dir) {
  if (!state_.design->has_abutment) {
    state_.modal_errors.push_back({"export", "Nothing to export yet: generate the abutment first (step 4).", true});
    return;
  }
  worker_.submit(
      "export to " + dir,
      [dir](DesignSession& s) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        const ExportPaths paths = s.export_all(dir);
        write_report(s, paths, dir + "/report.json");
      },
      false, true);
  state_.last_exports = {dir + "/crown.stl", dir + "/abutment.stl", dir + "/inner_crown.stl", dir + "/crown_solid.stl",
                         dir + "/report.json"};
  state_.toasts.push_back("exporting to " + dir);
  ++state_.export_count;
}

void App::request_screenshot(const std::string& path) {
  pending_screenshot_ = path;
}

void App::apply_recovery(RecoveryChoice choice) {
  if (choice == RecoveryChoice::Restore) {
    recovery_.restore();
    state_.session_path.clear();  // never saved by the user: Ctrl+S asks where
    state_.tool = Tool::Navigate;
    state_.last_exports.clear();
  } else if (choice == RecoveryChoice::Discard) {
    recovery_.discard();
  }
}

void App::auto_landmarks() {
  worker_.submit(
      "auto landmarks", [](DesignSession& s) { s.auto_landmarks(); }, false, true, true);
  if (state_.tool == Tool::PickLandmark) state_.tool = Tool::Navigate;
}

void App::find_unavoidable() {
  worker_.submit(
      "find unavoidable too-thick vertices", [](DesignSession& s) { (void)s.forced_too_thick(); }, false, true, true);
}

void App::generate_abutment() {
  const DesignParams p = state_.param_edit;
  worker_.submit(
      "generate abutment",
      [p](DesignSession& s) {
        p.validate();
        const json::Value a = params_to_json(p), b = params_to_json(s.params());
        if (!(a == b)) s.set_params(p);  // regenerates an existing abutment
        if (!s.has_abutment() || a == b) s.generate_abutment();
      },
      false, true, true);
}

void App::undo() {
  worker_.submit(
      "undo",
      [](DesignSession& s) {
        if (s.can_undo()) s.undo();
      },
      true, false);
}

void App::redo() {
  worker_.submit(
      "redo",
      [](DesignSession& s) {
        if (s.can_redo()) s.redo();
      },
      true, false);
}

void App::undo_to(int position) {
  worker_.submit(
      "history",
      [position](DesignSession& s) {
        while (s.history_position() > position && s.can_undo()) s.undo();
        while (s.history_position() < position && s.can_redo()) s.redo();
      },
      true, false);
}

void App::add_recent(const std::string& path) {
  std::error_code ec;
  const std::string abs = fs::absolute(path, ec).string();
  const std::string p = ec ? path : abs;
  auto& r = state_.recent;
  r.erase(std::remove(r.begin(), r.end(), p), r.end());
  r.insert(r.begin(), p);
  if (r.size() > 10) r.resize(10);
  save_recent();
}

void App::load_recent() {
  const std::string dir = config_dir();
  if (dir.empty()) return;
  std::ifstream in(dir + "/recent.txt");
  std::string line;
  while (std::getline(in, line) && state_.recent.size() < 10) {
    if (!line.empty()) state_.recent.push_back(line);
  }
}

void App::save_recent() const {
  const std::string dir = config_dir();
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::ostringstream s;
  for (const auto& r : state_.recent) s << r << '\n';
  try {
    write_file_atomically(dir + "/recent.txt", s.str());
  } catch (const std::exception&) {
    // The recent list is a convenience; failing to store it is not worth a dialog.
  }
}

// ---- machine-readable state ------------------------------------------------------------------------------

void App::write_status_file() {
  if (state_.options.status_file.empty()) return;
  const bool b = busy();
  const DesignSnapshot& d = *state_.design;
  const bool offer = recovery_.offer_open();
  const auto rb = recovery_.restore_button();
  std::ostringstream s;
  s << "busy=" << (b ? 1 : 0) << " serial=" << d.serial << " revision=" << d.revision << " tooth=" << d.has_tooth
    << " landmarks=" << d.has_landmarks << " frame=" << d.has_frame << " abutment=" << d.has_abutment
    << " dragging=" << d.dragging << " in_range=" << (d.has_abutment && d.report.all_in_range ? 1 : 0)
    << " history=" << d.history_position << " modified=" << d.modified << " exports=" << state_.export_count
    << " view=" << state_.view_x << "," << state_.view_y << "," << state_.view_w << "," << state_.view_h
    << " drag_at=" << state_.drag_anchor.x << "," << state_.drag_anchor.y << "," << state_.drag_anchor.z
    << " drag_to=" << state_.drag_anchor.x + state_.drag_offset.x << "," << state_.drag_anchor.y + state_.drag_offset.y
    << "," << state_.drag_anchor.z + state_.drag_offset.z << " recovery=" << offer
    << " autosaved=" << recovery_.autosaved_revision() << " restore_button=" << rb[0] << "," << rb[1] << "," << rb[2]
    << "," << rb[3] << " scale=" << state_.ui_scale << " vertices=" << d.crown_positions.size()
    << " quit_confirm=" << (state_.quit_confirm_open ? 1 : 0)
    << " dialog=" << (state_.browser.is_open() ? state_.browser.purpose : 0)
    << " cancelling=" << (worker_.cancelling() ? 1 : 0) << " flipped=" << d.frame_z_flipped
    << " section=" << (state_.view.section && d.has_frame ? 1 : 0) << "," << state_.view.section_axis << ","
    << state_.view.section_offset
    << " undercuts=" << (state_.view.show_undercuts && undercuts_serial_ == d.serial ? 1 : 0) << ","
    << undercuts_.undercut_area << "," << undercuts_.max_depth << " unavoidable_known=" << (d.forced ? 1 : 0)
    << " unavoidable=" << (d.forced ? d.forced->axial : -1) << "," << (d.forced ? d.forced->occlusal : -1)
    << " flip_button=" << state_.flip_button[0] << "," << state_.flip_button[1] << "," << state_.flip_button[2] << ","
    << state_.flip_button[3] << " loop=" << to_string(d.params.loop) << " paper_controls=" << state_.paper_controls
    << " loop_combo=" << state_.loop_combo[0] << "," << state_.loop_combo[1] << "," << state_.loop_combo[2] << ","
    << state_.loop_combo[3] << " paper_loop_item=" << state_.paper_loop_item[0] << "," << state_.paper_loop_item[1]
    << "," << state_.paper_loop_item[2] << "," << state_.paper_loop_item[3] << "\n";
  // Rewritten only when something in it changed (the line is cheap to build, the atomic write is not).
  if (s.str() == state_.last_status_line) return;
  state_.last_status_line = s.str();
  try {
    write_file_atomically(state_.options.status_file, s.str());
  } catch (const std::exception&) {
  }
}

void App::write_stats_file() {
  if (state_.options.stats_file.empty()) return;
  const FrameStats& f = state_.stats;
  json::Value v = json::Value::object();
  v["frames"] = static_cast<double>(f.frames);
  v["mean_frame_ms"] = f.frames > 0 ? f.total_ms / static_cast<double>(f.frames) : 0.0;
  json::Value drag = json::Value::object();
  drag["frames"] = static_cast<double>(f.drag_frame_ms.size());
  if (!f.drag_frame_ms.empty()) {
    const double sum = std::accumulate(f.drag_frame_ms.begin(), f.drag_frame_ms.end(), 0.0);
    const double mean = sum / static_cast<double>(f.drag_frame_ms.size());
    drag["mean_frame_ms"] = mean;
    drag["median_frame_ms"] = percentile(f.drag_frame_ms, 0.5);
    drag["p95_frame_ms"] = percentile(f.drag_frame_ms, 0.95);
    drag["max_frame_ms"] = static_cast<double>(*std::max_element(f.drag_frame_ms.begin(), f.drag_frame_ms.end()));
    drag["fps"] = mean > 0 ? 1000.0 / mean : 0.0;
  }
  drag["engine_updates"] = static_cast<double>(worker_.drag_updates_done());
  drag["engine_updates_coalesced"] = static_cast<double>(worker_.drag_updates_coalesced());
  drag["last_engine_update_ms"] = worker_.last_drag_update_ms();
  v["drag"] = drag;
  json::Value orbit = json::Value::object();
  orbit["frames"] = static_cast<double>(f.orbit_frame_ms.size());
  if (!f.orbit_frame_ms.empty()) {
    const double mean = std::accumulate(f.orbit_frame_ms.begin(), f.orbit_frame_ms.end(), 0.0) /
                        static_cast<double>(f.orbit_frame_ms.size());
    orbit["mean_frame_ms"] = mean;
    orbit["median_frame_ms"] = percentile(f.orbit_frame_ms, 0.5);
    orbit["p95_frame_ms"] = percentile(f.orbit_frame_ms, 0.95);
    orbit["fps"] = mean > 0 ? 1000.0 / mean : 0.0;
  }
  v["orbit"] = orbit;
  int fw = 0, fh = 0;
  if (window_ != nullptr) glfwGetFramebufferSize(window_, &fw, &fh);
  v["framebuffer"] = json::Value(json::Value::Array{json::Value(fw), json::Value(fh)});
  try {
    write_file_atomically(state_.options.stats_file, json::dump(v) + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crownlink: %s\n", e.what());
  }
}

}  // namespace crownlink::app
