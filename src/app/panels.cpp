// The ImGui panels of the application: menu, workflow (six steps), thickness, status bar, overlays, modals.
#include <crownlink/frame/landmarks.h>
#include <crownlink/viewer/colormap.h>

#include "app.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>

namespace crownlink::app {

namespace fs = std::filesystem;

namespace {

const char* kLandmarkNames[4] = {"A  buccal bump", "B  lingual bump", "C  mesial contact", "D  distal contact"};
const ImVec4 kDone(0.45f, 0.85f, 0.45f, 1.0f);
const ImVec4 kWarn(1.0f, 0.75f, 0.25f, 1.0f);
const ImVec4 kBad(1.0f, 0.40f, 0.35f, 1.0f);
const ImVec4 kDim(0.65f, 0.65f, 0.68f, 1.0f);

ImU32 to_u32(const glm::vec3& c, float a = 1.0f) {
  return ImGui::GetColorU32(ImVec4(c.r, c.g, c.b, a));
}

/// A step header: "3  Frame and classes" with a done mark.
bool step_header(int number, const char* title, bool done, bool open_default) {
  char label[128];
  std::snprintf(label, sizeof label, "%d  %s%s###step%d", number, title, done ? "   (done)" : "", number);
  if (done) ImGui::PushStyleColor(ImGuiCol_Text, kDone);
  const bool open = ImGui::CollapsingHeader(label, open_default ? ImGuiTreeNodeFlags_DefaultOpen : 0);
  if (done) ImGui::PopStyleColor();
  return open;
}

/// The colour bar of one region's range with the numbers under it.
void legend_bar(const char* name, const ThicknessRange& r, float width) {
  const float lo = static_cast<float>(r.lo), hi = static_cast<float>(r.hi);
  const float w = std::max(hi - lo, 1e-3f);
  const float v0 = std::max(0.0f, lo - w), v1 = hi + w;
  ImGui::Text("%s  %.2f - %.2f mm", name, lo, hi);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float h = ImGui::GetFontSize() * 0.9f;
  const int n = 90;
  for (int i = 0; i < n; ++i) {
    const float t = (static_cast<float>(i) + 0.5f) / n;
    const glm::vec3 c = viewer::range_color(v0 + t * (v1 - v0), lo, hi);
    dl->AddRectFilled(ImVec2(p.x + width * static_cast<float>(i) / n, p.y),
                      ImVec2(p.x + width * static_cast<float>(i + 1) / n + 0.5f, p.y + h), to_u32(c));
  }
  auto x_of = [&](float v) { return p.x + width * (v - v0) / (v1 - v0); };
  for (float tick : {lo, hi}) {
    dl->AddLine(ImVec2(x_of(tick), p.y - 2), ImVec2(x_of(tick), p.y + h + 2), IM_COL32(255, 255, 255, 230), 2.0f);
  }
  ImGui::Dummy(ImVec2(width, h + 2));
  char buf[32];
  const float y = ImGui::GetCursorScreenPos().y;
  for (float tick : {v0, lo, hi, v1}) {
    std::snprintf(buf, sizeof buf, "%.2f", tick);
    const float tw = ImGui::CalcTextSize(buf).x;
    dl->AddText(ImVec2(std::clamp(x_of(tick) - 0.5f * tw, p.x, p.x + width - tw), y), IM_COL32(220, 220, 220, 255),
                buf);
  }
  ImGui::Dummy(ImVec2(width, ImGui::GetFontSize()));
  ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.40f, 1), "too thin");
  ImGui::SameLine(width * 0.40f);
  ImGui::TextColored(ImVec4(0.45f, 0.85f, 0.45f, 1), "in range");
  ImGui::SameLine(width * 0.80f);
  ImGui::TextColored(ImVec4(0.45f, 0.60f, 1.0f, 1), "too thick");
}

}  // namespace

void App::draw_ui() {
  if (state_.options.view_only) {
    draw_labels();
    draw_figure_legend();
    draw_modals();
    return;
  }
  draw_menu();
  draw_workflow_panel();
  draw_thickness_panel();
  draw_status_bar();
  draw_overlays();
  draw_labels();
  draw_modals();

  if (auto chosen = state_.browser.draw()) {
    const std::string p = chosen->string();
    switch (static_cast<DialogPurpose>(state_.browser.purpose)) {
      case DialogPurpose::OpenTooth:
        open_tooth(p);
        break;
      case DialogPurpose::OpenSession:
        open_session(p);
        break;
      case DialogPurpose::SaveSession:
        save_session(p);
        break;
      case DialogPurpose::ExportDir:
        state_.export_dir = p;
        export_design(p);
        break;
      case DialogPurpose::Screenshot:
        request_screenshot(p);
        break;
      case DialogPurpose::OpenLandmarks: {
        worker_.submit(
            "landmarks from " + p,
            [p](DesignSession& s) {
              const Landmarks l = read_landmarks(p);
              for (int i = 0; i < 4; ++i) s.set_landmark(static_cast<char>('A' + i), l[i]);
            },
            false, true);
        break;
      }
      case DialogPurpose::None:
        break;
    }
  }
}

void App::draw_menu() {
  const DesignSnapshot& d = *state_.design;
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open tooth...", "Ctrl+O")) ask_open_tooth();
    if (ImGui::BeginMenu("Bundled teeth")) {
      std::vector<fs::path> files;
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(asset_teeth_dir(), ec)) {
        if (viewer::FileBrowser::matches(e.path(), {".stl", ".ply", ".obj"})) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) ImGui::TextDisabled("(no teeth in %s)", asset_teeth_dir().c_str());
      for (const auto& f : files) {
        if (ImGui::MenuItem(f.filename().string().c_str())) open_tooth(f.string());
      }
      ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("Recent", !state_.recent.empty())) {
      std::string chosen;
      for (const auto& r : state_.recent) {
        if (ImGui::MenuItem(r.c_str())) chosen = r;
      }
      if (!chosen.empty()) {
        if (viewer::FileBrowser::matches(chosen, {".json"})) {
          open_session(chosen);
        } else {
          open_tooth(chosen);
        }
      }
      ImGui::EndMenu();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Open session...", "Ctrl+Shift+O")) ask_open_session();
    if (ImGui::MenuItem("Save session", "Ctrl+S", false, d.has_tooth)) save_session_or_ask();
    if (ImGui::MenuItem("Save session as...", "Ctrl+Shift+S", false, d.has_tooth)) ask_save_session();
    ImGui::Separator();
    if (ImGui::MenuItem("Landmarks from file...", nullptr, false, d.has_tooth)) {
      state_.browser.set_pinned("", {});
      state_.browser.purpose = static_cast<int>(DialogPurpose::OpenLandmarks);
      state_.browser.open("Landmarks file", viewer::FileBrowser::Mode::OpenFile, {".json"}, fs::current_path());
    }
    if (ImGui::MenuItem("Export...", "Ctrl+E", false, d.has_abutment)) export_or_ask();
    if (ImGui::MenuItem("Export to another folder...", nullptr, false, d.has_abutment)) ask_export_folder();
    if (ImGui::MenuItem("Screenshot...", "F12")) {
      state_.browser.purpose = static_cast<int>(DialogPurpose::Screenshot);
      state_.browser.open("Save screenshot", viewer::FileBrowser::Mode::SaveFile, {".png"}, fs::current_path(),
                          "crownlink.png");
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) state_.quit_requested = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem("Undo", "Ctrl+Z", false, d.can_undo)) undo();
    if (ImGui::MenuItem("Redo", "Ctrl+Shift+Z / Ctrl+Y", false, d.can_redo)) redo();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    const viewer::StandardView views[] = {viewer::StandardView::Occlusal, viewer::StandardView::Buccal,
                                          viewer::StandardView::Lingual, viewer::StandardView::Mesial,
                                          viewer::StandardView::Distal};
    for (int i = 0; i < 5; ++i) {
      const std::string key = std::to_string(i + 1);
      if (ImGui::MenuItem(viewer::to_string(views[i]), key.c_str(), false, d.has_tooth)) set_standard_view(views[i]);
    }
    if (ImGui::MenuItem("Fit to view", "F")) fit_view();
    bool ortho = state_.view.projection == viewer::Projection::Orthographic;
    if (ImGui::MenuItem("Orthographic", "P", &ortho)) {
      state_.view.projection = ortho ? viewer::Projection::Orthographic : viewer::Projection::Perspective;
    }
    ImGui::Separator();
    ImGui::MenuItem("Crown", nullptr, &state_.view.show_crown);
    ImGui::MenuItem("Abutment", nullptr, &state_.view.show_abutment);
    bool undercuts = state_.view.show_undercuts;
    if (ImGui::MenuItem("Abutment undercuts", "I", &undercuts, d.has_abutment)) set_show_undercuts(undercuts);
    ImGui::MenuItem("Section", "C", &state_.view.section, d.has_frame);
    ImGui::MenuItem("Wireframe", "W", &state_.view.wireframe);
    ImGui::MenuItem("Frame axes", nullptr, &state_.view.show_frame);
    ImGui::MenuItem("Bounding box", nullptr, &state_.view.show_box);
    ImGui::MenuItem("Crown lattice", "L", &state_.view.show_lattice);
    ImGui::MenuItem("Landmarks", nullptr, &state_.view.show_landmarks);
    ImGui::SliderFloat("Crown opacity", &state_.view.crown_opacity, 0.1f, 1.0f, "%.2f");
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    if (ImGui::MenuItem("Keyboard and mouse", "F1")) state_.show_help = true;
    ImGui::EndMenu();
  }
  // Right side of the menu bar: what the engine is doing.
  const std::string running = worker_.running_label();
  if (!running.empty()) {
    ImGui::SameLine(ImGui::GetWindowWidth() - 360.0f * state_.ui_scale);
    ImGui::TextColored(kWarn, "working: %s", running.c_str());
  }
  ImGui::EndMainMenuBar();
}

void App::draw_workflow_panel() {
  const DesignSnapshot& d = *state_.design;
  ImGuiIO& io = ImGui::GetIO();
  const float s = state_.ui_scale;
  const float top = ImGui::GetFrameHeight();
  const float status_h = ImGui::GetFrameHeight() + 6.0f * s;
  ImGui::SetNextWindowPos(ImVec2(0, top), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(340.0f * s, io.DisplaySize.y - top - status_h), ImGuiCond_Always);
  state_.flip_button = {0, 0, 0, 0};                               // set again where the button is drawn (and visible)
  state_.loop_combo = state_.paper_loop_item = {0, 0, 0, 0};       // the same for step 4's loop combo
  ImGui::PushStyleColor(ImGuiCol_WindowBg, IM_COL32(0, 0, 0, 0));  // background cleared by the app (frame())
  ImGui::Begin("Workflow", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                   ImGuiWindowFlags_NoBringToFrontOnFocus);
  ImGui::PopStyleColor();

  // Once the abutment exists the first steps fold away (the technician can reopen them).
  const bool fold = state_.fold_early_steps;
  state_.fold_early_steps = false;
  if (fold) ImGui::SetNextItemOpen(false);
  draw_load_step(d);
  if (fold) ImGui::SetNextItemOpen(false);
  draw_landmarks_step(d);
  if (fold) ImGui::SetNextItemOpen(false);
  draw_frame_step(d);
  draw_abutment_step(d);
  draw_design_step(d);
  draw_export_step(d);
  draw_warnings_and_history(d);
  ImGui::End();
}

/// Step 1: the tooth loaded, or how to load one.
void App::draw_load_step(const DesignSnapshot& d) {
  if (!step_header(1, "Load the tooth", d.has_tooth, true)) return;
  if (d.has_tooth) {
    ImGui::TextWrapped("%s", fs::path(d.tooth_name).filename().string().c_str());
    ImGui::TextColored(kDim, "%zu vertices, %zu triangles", d.crown_positions.size(),
                       d.indices ? d.indices->size() / 3 : 0);
  } else {
    ImGui::TextWrapped("Open a standard tooth (STL, PLY or OBJ in mm): File > Open, or drop a file here.");
  }
  if (ImGui::Button("Open tooth...")) ask_open_tooth();
  ImGui::SameLine();
  if (ImGui::Button("Bundled molar")) open_tooth(default_tooth_path());
}

/// Step 2: the four landmarks, picked or automatic (SEF).
void App::draw_landmarks_step(const DesignSnapshot& d) {
  if (!step_header(2, "Pick landmarks A-D (SEF)", d.has_landmarks, true)) return;
  const float s = state_.ui_scale;
  ImGui::BeginDisabled(!d.has_tooth);
  if (ImGui::Button("Auto (A)")) auto_landmarks();
  ImGui::SameLine();
  const bool picking = state_.tool == Tool::PickLandmark;
  if (ImGui::Button(picking ? "Stop picking" : "Pick all")) {
    state_.tool = picking ? Tool::Navigate : Tool::PickLandmark;
    state_.pick_index = 0;
  }
  ImGui::PushStyleColor(ImGuiCol_Text, kDim);
  ImGui::TextWrapped("Click near each feature; SEF takes the most salient vertex within 2 mm of the click.");
  ImGui::PopStyleColor();
  for (int i = 0; i < 4; ++i) {
    ImGui::PushID(i);
    const auto& lm = d.landmarks[static_cast<std::size_t>(i)];
    const bool active = state_.tool == Tool::PickLandmark && state_.pick_index == i;
    if (ImGui::Button(active ? "click..." : "Pick", ImVec2(60.0f * s, 0))) {
      state_.tool = Tool::PickLandmark;
      state_.pick_index = i;
    }
    ImGui::SameLine();
    if (lm) {
      ImGui::TextColored(kDone, "%s", kLandmarkNames[i]);
      ImGui::Indent(68.0f * s);
      ImGui::PushStyleColor(ImGuiCol_Text, kDim);
      ImGui::TextWrapped("vertex %d, K = %.3g /mm2, %.2f mm from the click", lm->vertex, lm->gaussian_curvature,
                         (lm->point - lm->seed).norm());
      ImGui::PopStyleColor();
      if (!lm->why.empty()) ImGui::TextWrapped("%s", lm->why.c_str());
      ImGui::Unindent(68.0f * s);
    } else {
      ImGui::Text("%s", kLandmarkNames[i]);
    }
    ImGui::PopID();
  }
  ImGui::EndDisabled();
}

/// Step 3: the tooth frame, its standard views and the classes.
void App::draw_frame_step(const DesignSnapshot& d) {
  if (!step_header(3, "Frame and classes", d.has_frame, d.has_landmarks)) return;
  if (!d.has_frame) {
    ImGui::TextColored(kDim, "The frame follows from the four landmarks.");
  } else {
    const Vec3 e = d.box.extent();
    ImGui::Text("box %.2f x %.2f x %.2f mm", e.x(), e.y(), e.z());
    int occ = 0, margin = 0, transition = 0;
    for (auto v : d.occlusal) occ += v;
    for (auto v : d.margin) {
      margin += v == 1 ? 1 : 0;
      transition += v == 2 ? 1 : 0;
    }
    ImGui::Text("occlusal %d, axial %d, margin band %d", occ, static_cast<int>(d.occlusal.size()) - occ, margin);
    if (d.params.transition_band > 0)
      ImGui::Text("transition band %d (within %.1f mm of the other region)", transition, d.params.transition_band);
    for (const auto& n : d.frame_notes) ImGui::TextWrapped("%s", n.c_str());
    const char* names[] = {"Occl", "Bucc", "Ling", "Mes", "Dist"};
    const viewer::StandardView views[] = {viewer::StandardView::Occlusal, viewer::StandardView::Buccal,
                                          viewer::StandardView::Lingual, viewer::StandardView::Mesial,
                                          viewer::StandardView::Distal};
    for (int i = 0; i < 5; ++i) {
      if (i > 0) ImGui::SameLine();
      if (ImGui::Button(names[i])) set_standard_view(views[i]);
    }
    if (ImGui::Button("Flip Z")) flip_frame_z();
    {
      const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
      if (ImGui::IsItemVisible()) state_.flip_button = {lo.x, lo.y, hi.x - lo.x, hi.y - lo.y};
    }
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("Reverse the occlusal direction Z (and Y); the abutment is built afresh on the new frame");
    }
    ImGui::SameLine();
    ImGui::TextColored(kDim, "%s", d.frame_z_flipped ? "Z flipped by you" : "Z as found");
    ImGui::Checkbox("axes", &state_.view.show_frame);
    ImGui::SameLine();
    ImGui::Checkbox("box", &state_.view.show_box);
    ImGui::SameLine();
    bool regions = state_.view.color == ColorMode::Regions;
    if (ImGui::Checkbox("classes (R)", &regions)) {
      state_.view.color = regions ? ColorMode::Regions : ColorMode::Plain;
      state_.colors_dirty = true;
    }
  }
}

/// Step 4: the ranges, the thickness loop and its parameters; Generate.
void App::draw_abutment_step(const DesignSnapshot& d) {
  if (!step_header(4, "Initial abutment", d.has_abutment, d.has_frame)) return;
  const float s = state_.ui_scale;
  ImGui::BeginDisabled(!d.has_frame);
  DesignParams& p = state_.param_edit;
  // What shapes the abutment first: the ranges (every loop) and the loop. The paper's depths, smoothing,
  // and linkage are greyed out where the loop does not read them (params_without_effect).
  float ax[2] = {static_cast<float>(p.ranges.axial.lo), static_cast<float>(p.ranges.axial.hi)};
  float oc[2] = {static_cast<float>(p.ranges.occlusal.lo), static_cast<float>(p.ranges.occlusal.hi)};
  ImGui::SetNextItemWidth(150.0f * s);
  if (ImGui::DragFloat2("axial range (mm)", ax, 0.01f, 0.2f, 4.0f, "%.2f")) {
    p.ranges.axial.lo = ax[0];
    p.ranges.axial.hi = ax[1];
  }
  ImGui::SetNextItemWidth(150.0f * s);
  if (ImGui::DragFloat2("occlusal range (mm)", oc, 0.01f, 0.2f, 4.0f, "%.2f")) {
    p.ranges.occlusal.lo = oc[0];
    p.ranges.occlusal.hi = oc[1];
  }
  // A combo of selectables rather than ImGui::Combo, so that scripts find the paper's entry (status file).
  const char* const loops[2] = {"CrownLink", "paper (Eq. 4.7)"};
  const int loop = p.loop == LoopVariant::Paper ? 1 : 0;
  ImGui::SetNextItemWidth(150.0f * s);
  const bool loop_open = ImGui::BeginCombo("thickness loop", loops[loop]);
  if (!loop_open) {
    const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    state_.loop_combo = ImGui::IsItemVisible() ? std::array<float, 4>{lo.x, lo.y, hi.x - lo.x, hi.y - lo.y}
                                               : std::array<float, 4>{0, 0, 0, 0};
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "CrownLink: the abutment is the crown eroded so that every crown vertex keeps its range's\n"
          "minimum (docs/algorithms/lffd.md). Paper: the crown scaled by D_axial / D_occlusion and\n"
          "smoothed, then corrected by Eq. 4.7 through a 5x5x5 lattice.");
  } else {
    for (int i = 0; i < 2; ++i) {
      if (ImGui::Selectable(loops[i], loop == i)) p.loop = i == 1 ? LoopVariant::Paper : LoopVariant::CrownLink;
      if (i == 1) {
        const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
        state_.paper_loop_item = {lo.x, lo.y, hi.x - lo.x, hi.y - lo.y};
      }
      if (loop == i) ImGui::SetItemDefaultFocus();
    }
    ImGui::EndCombo();
  }
  if (!loop_open) state_.paper_loop_item = {0, 0, 0, 0};
  const std::vector<std::string> unread = params_without_effect(p);
  auto unread_by_loop = [&unread](const char* key) {
    return std::find(unread.begin(), unread.end(), key) != unread.end();
  };
  float da = static_cast<float>(p.d_axial), dz = static_cast<float>(p.d_occlusion);
  state_.paper_controls = !unread_by_loop("d_axial");
  ImGui::BeginDisabled(unread_by_loop("d_axial"));
  ImGui::SetNextItemWidth(150.0f * s);
  if (ImGui::SliderFloat("D_axial (mm)", &da, 0.5f, 2.5f, "%.2f")) p.d_axial = da;
  ImGui::SetNextItemWidth(150.0f * s);
  if (ImGui::SliderFloat("D_occlusion (mm)", &dz, 0.5f, 3.0f, "%.2f")) p.d_occlusion = dz;
  ImGui::EndDisabled();
  ImGui::BeginDisabled(unread_by_loop("smoothing_iterations"));
  ImGui::SetNextItemWidth(150.0f * s);
  ImGui::SliderInt("smoothing passes", &p.abutment_smoothing_iterations, 0, 50);
  ImGui::EndDisabled();
  if (unread_by_loop("d_axial") || unread_by_loop("smoothing_iterations")) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(kDim, "Greyed: the paper's loop only. Ours places the abutment from the crown and the ranges.");
    ImGui::PopTextWrapPos();
  }
  if (ImGui::TreeNode("Ranges and more")) {
    float mb = static_cast<float>(p.margin_band), cg = static_cast<float>(p.cement_gap);
    if (ImGui::DragFloat("margin band (mm)", &mb, 0.01f, 0.0f, 3.0f, "%.2f")) p.margin_band = mb;
    if (ImGui::DragFloat("cement gap (mm)", &cg, 0.005f, 0.0f, 0.3f, "%.3f")) p.cement_gap = cg;
    // Beyond the paper, off by default (docs/algorithms/lffd.md, "Can the requirement be met at all?").
    float tb = static_cast<float>(p.transition_band), sa = static_cast<float>(p.steep_occlusal_angle);
    if (ImGui::DragFloat("transition band (mm, 0 = off)", &tb, 0.01f, 0.0f, 3.0f, "%.2f")) p.transition_band = tb;
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "Vertices this close to the other region are reported apart: never thinner than the\n"
          "minimum, but allowed above the maximum (the line angle).");
    if (ImGui::DragFloat("steep occlusal as axial (deg, 180 = off)", &sa, 0.5f, 1.0f, 180.0f, "%.0f"))
      p.steep_occlusal_angle = sa;
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "Occlusal-box vertices whose normal is farther than this from Z are judged axial\n"
          "(an incisor's labial and lingual incisal third).");
    ImGui::Checkbox("path of insertion along Z", &p.path_of_insertion);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "The abutment keeps no undercut, so the crown can be seated along -Z; the crown is then\n"
          "thicker than the axial maximum below its height of contour (docs/open-decisions.md, 3).");
    ImGui::BeginDisabled(!p.path_of_insertion);
    float taper = static_cast<float>(p.insertion_taper);
    if (ImGui::DragFloat("taper (deg per wall)", &taper, 0.1f, 0.0f, 15.0f, "%.1f")) p.insertion_taper = taper;
    ImGui::EndDisabled();
    ImGui::SliderInt("max loop iterations", &p.max_iterations, 1, 100);
    int mode = static_cast<int>(p.linkage);
    ImGui::BeginDisabled(unread_by_loop("linkage"));
    ImGui::Combo("linkage", &mode, "none (Fig. 8b)\0proportional (Fig. 8c)\0limited (Fig. 8d)\0");
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip(
          "How the abutment follows a drag before the paper's loop corrects it. Our loop places\n"
          "the abutment afresh from the crown, so the linkage changes nothing there.");
    p.linkage = static_cast<LinkageMode>(mode);
    if (ImGui::Button("Defaults")) p = DesignParams{};
    ImGui::TreePop();
  }
  if (ImGui::Button(d.has_abutment ? "Regenerate (G)" : "Generate (G)")) generate_abutment();
  ImGui::SameLine();
  if (ImGui::Button("Reset fields")) state_.param_edit = d.params;
  ImGui::EndDisabled();
}

/// Step 5: the drag tool, the brush and what the view shows.
void App::draw_design_step(const DesignSnapshot& d) {
  if (!step_header(5, "Design the crown", false, d.has_abutment)) return;
  const float s = state_.ui_scale;
  ImGui::BeginDisabled(!d.has_abutment);
  bool design = state_.tool == Tool::Design;
  if (ImGui::Checkbox("Drag tool (D)", &design)) state_.tool = design ? Tool::Design : Tool::Navigate;
  ImGui::SetNextItemWidth(150.0f * s);
  ImGui::SliderFloat("brush radius (mm)", &state_.brush_radius, 0.0f, 5.0f, "%.2f");
  ImGui::SetNextItemWidth(150.0f * s);
  ImGui::SliderFloat("crown opacity (T)", &state_.view.crown_opacity, 0.1f, 1.0f, "%.2f");
  ImGui::Checkbox("abutment", &state_.view.show_abutment);
  ImGui::SameLine();
  ImGui::Checkbox("lattice (L)", &state_.view.show_lattice);
  ImGui::SameLine();
  ImGui::Checkbox("wire (W)", &state_.view.wireframe);
  bool undercuts = state_.view.show_undercuts;
  if (ImGui::Checkbox("undercuts (I)", &undercuts)) set_show_undercuts(undercuts);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "The abutment where a crown seated along the frame's -Z could not pass: orange just\n"
        "under the widest part, magenta 0.5 mm deep or more (how far the surface above\n"
        "overhangs it). Step 4's 'path of insertion along Z' (Ranges and more) makes an\n"
        "abutment with next to none.");
  if (state_.view.show_undercuts && undercuts_serial_ >= 0) {
    ImGui::TextColored(kDim, "undercut %.1f of %.1f mm2 of the abutment,\ndeepest %.2f mm (along Z)",
                       undercuts_.undercut_area, undercuts_.area, undercuts_.max_depth);
  }
  ImGui::Checkbox("section (C)", &state_.view.section);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "Cut the crown and the abutment by a plane through the frame's origin: the half toward\n"
        "you is cut away, the cut outlined (the crown in its colours, the abutment cyan), so the\n"
        "wall between them shows. Drags work on what is left.");
  if (state_.view.section) {
    const int a = state_.view.section_axis == 0 ? 0 : 1;
    ImGui::SameLine();
    // Look straight at the cut: along the frame's y (mesial view) or x (buccal view).
    if (ImGui::SmallButton("face the cut"))
      set_standard_view(a == 1 ? viewer::StandardView::Mesial : viewer::StandardView::Buccal);
    ImGui::RadioButton("bucco-lingual", &state_.view.section_axis, 1);
    ImGui::SameLine();
    ImGui::RadioButton("mesio-distal", &state_.view.section_axis, 0);
    ImGui::SetNextItemWidth(150.0f * s);
    ImGui::SliderFloat("section at (mm)", &state_.view.section_offset, static_cast<float>(d.box.min[a]),
                       static_cast<float>(d.box.max[a]), "%.2f");
  }
  ImGui::PushTextWrapPos(0.0f);  // wrapped at the panel's edge, whatever the font scale
  ImGui::TextColored(kDim,
                     "Left-drag on the crown moves it in the view plane; the abutment follows. Esc cancels a drag.");
  ImGui::PopTextWrapPos();
  ImGui::EndDisabled();
}

/// Step 6: the export folder, the exports and the session.
void App::draw_export_step(const DesignSnapshot& d) {
  if (!step_header(6, "Export", !state_.last_exports.empty(), d.has_abutment)) return;
  ImGui::BeginDisabled(!d.has_abutment);
  ImGui::TextColored(kDim, "folder: %s", state_.export_dir.empty() ? "(ask)" : state_.export_dir.c_str());
  if (ImGui::Button("Export (Ctrl+E)")) export_or_ask();
  ImGui::SameLine();
  if (ImGui::Button("Choose folder...")) ask_export_folder();
  if (ImGui::Button("Save session")) ask_save_session();  // its own line: three buttons overflow the panel
  for (const auto& e : state_.last_exports) ImGui::TextColored(kDim, "%s", fs::path(e).filename().string().c_str());
  ImGui::EndDisabled();
}

/// Under the steps: the engine's last warnings and the design's history (undo to any step).
void App::draw_warnings_and_history(const DesignSnapshot& d) {
  if (!d.all_warnings.empty()) {
    char label[64];
    std::snprintf(label, sizeof label, "Warnings (%zu)###warnings", d.all_warnings.size());
    if (ImGui::CollapsingHeader(label, ImGuiTreeNodeFlags_DefaultOpen)) {
      const std::size_t n = d.all_warnings.size();
      ImGui::PushStyleColor(ImGuiCol_Text, kWarn);
      for (std::size_t i = n > 8 ? n - 8 : 0; i < n; ++i) ImGui::TextWrapped("- %s", d.all_warnings[i].c_str());
      ImGui::PopStyleColor();
    }
  }
  if (ImGui::CollapsingHeader("History", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::BeginDisabled(!d.can_undo);
    if (ImGui::Button("Undo")) undo();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!d.can_redo);
    if (ImGui::Button("Redo")) redo();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::TextColored(kDim, "%d of %zu applied", d.history_position, d.history.size());
    for (std::size_t i = 0; i < d.history.size(); ++i) {
      ImGui::PushID(static_cast<int>(i));
      const bool applied = static_cast<int>(i) < d.history_position;
      if (!applied) ImGui::PushStyleColor(ImGuiCol_Text, kDim);
      const std::string label = std::to_string(i + 1) + ". " + d.history[i];
      if (ImGui::Selectable(label.c_str(), static_cast<int>(i) + 1 == d.history_position)) {
        undo_to(static_cast<int>(i) + 1);
      }
      if (!applied) ImGui::PopStyleColor();
      ImGui::PopID();
    }
  }
}

void App::draw_thickness_panel() {
  const DesignSnapshot& d = *state_.design;
  ImGuiIO& io = ImGui::GetIO();
  const float s = state_.ui_scale;
  const float top = ImGui::GetFrameHeight();
  const float status_h = ImGui::GetFrameHeight() + 6.0f * s;
  const float w = 380.0f * s;
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - w, top), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(w, io.DisplaySize.y - top - status_h), ImGuiCond_Always);
  ImGui::PushStyleColor(ImGuiCol_WindowBg, IM_COL32(0, 0, 0, 0));  // background cleared by the app (frame())
  ImGui::Begin("Thickness", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                   ImGuiWindowFlags_NoBringToFrontOnFocus);
  ImGui::PopStyleColor();
  int mode = static_cast<int>(state_.view.color);
  ImGui::Text("Colour:");
  ImGui::SameLine();
  bool changed = ImGui::RadioButton("plain", &mode, 0);
  ImGui::SameLine();
  changed |= ImGui::RadioButton("classes", &mode, 1);
  ImGui::SameLine();
  changed |= ImGui::RadioButton("thickness (H)", &mode, 2);
  if (changed) {
    state_.view.color = static_cast<ColorMode>(mode);
    state_.colors_dirty = true;
  }
  if (!d.has_abutment) {
    ImGui::TextColored(kDim, "The thickness appears once the abutment exists (step 4).");
    ImGui::End();
    return;
  }
  ImGui::Separator();
  const float bar_w = ImGui::GetContentRegionAvail().x - 8.0f * s;
  legend_bar("Axial", d.params.ranges.axial, bar_w);
  legend_bar("Occlusal", d.params.ranges.occlusal, bar_w);
  ImGui::TextColored(kDim,
                     "Crown outer surface to abutment (point-to-surface);\nthe ceramic is %.2f mm thinner (cement "
                     "gap).\nGrey: margin band, not held to the range%s",
                     d.params.cement_gap,
                     d.params.transition_band > 0 ? ";\ntransition band, held to the minimum only." : ".");
  ImGui::Separator();
  draw_hover_thickness(d);
  for (int region = 0; region < 2; ++region) draw_thickness_histogram(d, region);
  draw_region_table(d);
  draw_update_timings(d);
  ImGui::End();
}

/// The thickness under the cursor, its region and its verdict.
void App::draw_hover_thickness(const DesignSnapshot& d) const {
  if (state_.hover_valid && state_.hover) {
    const int v = state_.hover->nearest_vertex;
    const bool occ =
        v >= 0 && static_cast<std::size_t>(v) < d.occlusal.size() && d.occlusal[static_cast<std::size_t>(v)];
    const int band =
        v >= 0 && static_cast<std::size_t>(v) < d.margin.size() ? d.margin[static_cast<std::size_t>(v)] : 0;
    const ThicknessRange& r = occ ? d.params.ranges.occlusal : d.params.ranges.axial;
    const float t = state_.hover_thickness;
    const char* verdict = t < r.lo ? "too thin" : t > r.hi ? "too thick" : "in range";
    const ImVec4 col = t < r.lo ? kBad : t > r.hi ? ImVec4(0.45f, 0.6f, 1.0f, 1.0f) : kDone;
    ImGui::Text("Under the cursor:");
    ImGui::SameLine();
    ImGui::TextColored(col, "%.3f mm  %s %s%s", t, occ ? "occlusal" : "axial", verdict,
                       band == 1   ? " (margin band)"
                       : band == 2 ? " (transition band)"
                                   : "");
  } else {
    ImGui::TextColored(kDim, "Under the cursor: -");
  }
}

/// One region's histogram (region 0 axial, 1 occlusal; the bands apart): bars in the heatmap's colours,
/// the range's bounds as white lines.
void App::draw_thickness_histogram(const DesignSnapshot& d, int region) const {
  const float s = state_.ui_scale;
  const ThicknessRange& r = region == 1 ? d.params.ranges.occlusal : d.params.ranges.axial;
  const float lo = static_cast<float>(r.lo), hi = static_cast<float>(r.hi), wr = std::max(hi - lo, 1e-3f);
  const float v0 = std::max(0.0f, lo - wr), v1 = hi + wr;
  constexpr int kBins = 30;
  float bins[kBins] = {};
  int counted = 0;
  for (std::size_t i = 0; i < d.thickness.size() && i < d.occlusal.size(); ++i) {
    if (d.occlusal[i] != region || (i < d.margin.size() && d.margin[i]) || !std::isfinite(d.thickness[i])) continue;
    const float t = std::clamp((d.thickness[i] - v0) / (v1 - v0), 0.0f, 0.9999f);
    bins[static_cast<int>(t * kBins)] += 1.0f;
    ++counted;
  }
  // Bars in the heatmap's colours, the range bounds as white lines.
  ImGui::Text("%s: %d vertices (%s apart)", region == 1 ? "Occlusal" : "Axial", counted,
              d.params.transition_band > 0 ? "both bands" : "margin band");
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float hw = ImGui::GetContentRegionAvail().x - 8.0f * s, hh = 52.0f * s;
  dl->AddRectFilled(p0, ImVec2(p0.x + hw, p0.y + hh), IM_COL32(30, 32, 38, 255));
  float peak = 1.0f;
  for (float b : bins) peak = std::max(peak, b);
  for (int b = 0; b < kBins; ++b) {
    const float x0 = p0.x + hw * static_cast<float>(b) / kBins, x1 = p0.x + hw * static_cast<float>(b + 1) / kBins;
    const float centre = v0 + (static_cast<float>(b) + 0.5f) * (v1 - v0) / kBins;
    const float y = p0.y + hh - (hh - 2.0f) * bins[b] / peak;
    dl->AddRectFilled(ImVec2(x0 + 0.5f, y), ImVec2(x1 - 0.5f, p0.y + hh), to_u32(viewer::range_color(centre, lo, hi)));
  }
  for (float tick : {lo, hi}) {
    const float x = p0.x + hw * (tick - v0) / (v1 - v0);
    dl->AddLine(ImVec2(x, p0.y), ImVec2(x, p0.y + hh), IM_COL32(255, 255, 255, 200), 1.5f);
  }
  ImGui::Dummy(ImVec2(hw, hh));
  ImGui::TextColored(kDim, "%.2f", v0);
  ImGui::SameLine(hw - ImGui::CalcTextSize("0.00 mm").x);
  ImGui::TextColored(kDim, "%.2f mm", v1);
}

/// Per region: count, min, max, mean, % in range and a "show" button framing the worst vertex; then how
/// many of the too-thick vertices no abutment could fix (U).
void App::draw_region_table(const DesignSnapshot& d) {
  const ThicknessReport& rep = d.report;
  ImGui::TextColored(rep.all_in_range ? kDone : kBad,
                     rep.all_in_range ? "All thickness in range" : "Some thickness out of range");
  if (ImGui::BeginTable("regions", 7,
                        ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit)) {
    ImGui::TableSetupColumn("region");
    ImGui::TableSetupColumn("n");
    ImGui::TableSetupColumn("min");
    ImGui::TableSetupColumn("max");
    ImGui::TableSetupColumn("mean");
    ImGui::TableSetupColumn("% ok");
    ImGui::TableSetupColumn("worst");
    ImGui::TableHeadersRow();
    const struct {
      const char* name;
      const RegionStats* st;
    } rows[] = {
        {"axial", &rep.axial}, {"occlusal", &rep.occlusal}, {"margin", &rep.margin}, {"transition", &rep.transition}};
    for (const auto& row : rows) {
      if (row.st == &rep.transition && d.params.transition_band <= 0) continue;
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(row.name);
      ImGui::TableNextColumn();
      ImGui::Text("%d", row.st->count);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", row.st->min);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", row.st->max);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", row.st->mean);
      ImGui::TableNextColumn();
      ImGui::TextColored(row.st->in_range_fraction >= 0.9995 ? kDone : kWarn, "%.1f",
                         100.0 * row.st->in_range_fraction);
      ImGui::TableNextColumn();
      if (!row.st->worst.empty()) {
        const int v = row.st->worst.front();
        ImGui::PushID(row.name);
        if (ImGui::SmallButton("show")) frame_vertex(v);  // the number in the tooltip: it fits the panel
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("look at vertex %d, the region's worst", v);
        ImGui::PopID();
      } else {
        ImGui::TextColored(kDim, "-");
      }
    }
    ImGui::EndTable();
  }
  if (d.has_abutment && !rep.all_in_range) {
    const int thick = rep.axial.above + rep.occlusal.above;
    if (d.forced) {
      // Too thick where no abutment keeping every minimum reaches the range: the crown's shape, not
      // the solver (docs/algorithms/lffd.md, "Can the requirement be met at all?").
      ImGui::TextColored(kDim, "Too thick whatever the abutment does:");
      ImGui::TextColored(kDim, "  axial %d of %d, occlusal %d of %d", d.forced->axial, rep.axial.above,
                         d.forced->occlusal, rep.occlusal.above);
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "No abutment that keeps every minimum can bring these vertices into range:\n"
            "the crown is too thick there whatever the abutment does.");
    } else if (thick > 0 && !d.dragging) {
      if (ImGui::SmallButton("Which are unavoidable? (U)")) find_unavoidable();
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Counts the too-thick vertices no abutment keeping the minima could fix\n"
            "(about a second on a molar).");
    }
  }
}

/// The last update's timings like the paper's Table 1, the frame times and the engine's drag updates.
void App::draw_update_timings(const DesignSnapshot& d) const {
  const float s = state_.ui_scale;
  ImGui::Separator();
  const StageTimings& t = d.timings;
  ImGui::Text("Last update (ms)");
  if (ImGui::BeginTable("timings", 2, ImGuiTableFlags_Borders | ImGuiTableFlags_SizingFixedFit)) {
    const struct {
      const char* name;
      double v;
    } rows[] = {{"DMFFD crown", t.dmffd_crown_ms},
                {"abutment (DMFFD / erosion)", t.dmffd_abutment_ms},
                {"thickness detection", t.thickness_ms},
                {"smoothing", t.smoothing_ms},
                {"total", t.total_ms}};
    const ErosionStageTimes& e = t.erosion;
    for (const auto& row : rows) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(row.name);
      // Our loop's solve by stage (docs/algorithms/lffd.md); all zero with the paper's loop.
      if (&row == &rows[1] && e.sum() > 0 && ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Our loop's solve by stage (ms):\n  setup %.1f\n  placement along the rays %.1f\n  crossing repair "
            "%.1f\n  relaxation and untangling %.1f\n  correction rounds %.1f",
            e.setup_ms, e.placement_ms, e.crossing_repair_ms, e.relaxation_ms, e.corrections_ms);
      ImGui::TableNextColumn();
      ImGui::Text("%8.1f", row.v);
    }
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted("iterations");
    ImGui::TableNextColumn();
    ImGui::TextColored(t.converged ? kDone : kWarn, "%d%s", t.iterations, t.converged ? "" : " (not converged)");
    ImGui::EndTable();
  }
  const auto& rec = state_.stats.recent_ms;
  if (!rec.empty()) {
    std::vector<float> v(rec.begin(), rec.end());
    const float last = v.back();
    const float mean = std::accumulate(v.begin(), v.end(), 0.0f) / static_cast<float>(v.size());
    char overlay[96];
    std::snprintf(overlay, sizeof overlay, "frame %.1f ms (mean %.1f, %.0f fps)", last, mean,
                  mean > 0 ? 1000.0f / mean : 0.0f);
    ImGui::PlotLines("##frames", v.data(), static_cast<int>(v.size()), 0, overlay, 0.0f, 100.0f,
                     ImVec2(ImGui::GetContentRegionAvail().x, 44.0f * s));
  }
  ImGui::PushStyleColor(ImGuiCol_Text, kDim);
  ImGui::TextWrapped("engine per drag update: %.1f ms (%lld computed, %lld mouse moves merged)",
                     worker_.last_drag_update_ms(), worker_.drag_updates_done(), worker_.drag_updates_coalesced());
  ImGui::PopStyleColor();
}

void App::draw_status_bar() {
  ImGuiIO& io = ImGui::GetIO();
  const float h = ImGui::GetFrameHeight() + 6.0f * state_.ui_scale;
  ImGui::SetNextWindowPos(ImVec2(0, io.DisplaySize.y - h), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, h), ImGuiCond_Always);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8.0f, 3.0f));
  ImGui::PushStyleColor(ImGuiCol_WindowBg, IM_COL32(0, 0, 0, 0));  // background cleared by the app (frame())
  ImGui::Begin("##status", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                   ImGuiWindowFlags_NoBringToFrontOnFocus);
  ImGui::PopStyleColor();
  const char* tool = state_.tool == Tool::Design         ? "Drag tool"
                     : state_.tool == Tool::PickLandmark ? "Picking"
                                                         : "Navigate";
  ImGui::Text("%s", tool);
  ImGui::SameLine();
  if (state_.tool == Tool::PickLandmark) {
    ImGui::TextColored(kWarn, "click near %s", kLandmarkNames[state_.pick_index]);
  } else if (state_.tool == Tool::Design) {
    ImGui::TextColored(kDim, "drag the crown | brush %.2f mm ([ ])", state_.brush_radius);
  } else {
    ImGui::TextColored(kDim, "left: orbit  middle/right: pan  wheel: zoom  1-5: views  F: fit");
  }
  ImGui::SameLine();
  ImGui::TextColored(kDim, " | %s%s",
                     state_.view.projection == viewer::Projection::Perspective ? "perspective" : "orthographic",
                     state_.design->modified ? " | unsaved changes" : "");
  if (!state_.toasts.empty()) {
    ImGui::SameLine();
    ImGui::TextColored(kDim, " | %s", state_.toasts.back().c_str());
  }
  ImGui::End();
  ImGui::PopStyleVar();
}

void App::draw_overlays() {
  const DesignSnapshot& d = *state_.design;
  ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplayFramebufferScale.x > 0 ? io.DisplayFramebufferScale.x : 1.0f;
  const float sy = io.DisplayFramebufferScale.y > 0 ? io.DisplayFramebufferScale.y : 1.0f;
  const ImVec2 view_pos(static_cast<float>(state_.view_x) / sx, static_cast<float>(state_.view_y) / sy);
  const float view_w = static_cast<float>(state_.view_w) / sx;
  // Warnings of the last operation, at the top of the view, where the technician looks.
  if (!d.warnings.empty() || !d.has_tooth) {
    ImGui::SetNextWindowPos(ImVec2(view_pos.x + 8.0f, view_pos.y + 8.0f), ImGuiCond_Always);
    ImGui::SetNextWindowSizeConstraints(ImVec2(0, 0), ImVec2(view_w - 16.0f, 400.0f));
    ImGui::SetNextWindowBgAlpha(0.80f);
    ImGui::Begin("##warnings", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs);
    if (!d.has_tooth) {
      ImGui::TextUnformatted("No tooth loaded: File > Open (Ctrl+O) or drop an STL/PLY/OBJ file here.");
    }
    ImGui::PushTextWrapPos(view_w - 40.0f);
    for (const auto& w : d.warnings) ImGui::TextColored(kWarn, "! %s", w.c_str());
    ImGui::PopTextWrapPos();
    ImGui::End();
  }
  // Next step hint at the bottom of the view.
  const char* hint = nullptr;
  if (d.has_tooth && !d.has_landmarks) {
    hint = "Step 2: press A for automatic landmarks, or Pick and click near A, B, C, D";
  } else if (d.has_landmarks && !d.has_abutment) {
    hint = "Step 4: press G to generate the abutment";
  } else if (d.has_abutment && state_.tool != Tool::Design) {
    hint = "Step 5: press D for the drag tool, then drag the crown";
  }
  const std::string running = worker_.running_label();
  if (hint != nullptr || !running.empty()) {
    const float view_h = static_cast<float>(state_.view_h) / sy;
    ImGui::SetNextWindowPos(ImVec2(view_pos.x + view_w * 0.5f, view_pos.y + view_h - 10.0f), ImGuiCond_Always,
                            ImVec2(0.5f, 1.0f));
    ImGui::SetNextWindowBgAlpha(0.65f);
    const bool cancellable = worker_.can_cancel();
    ImGui::Begin("##hint", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav |
                     (cancellable ? 0 : ImGuiWindowFlags_NoInputs));
    if (worker_.cancelling()) {
      ImGui::TextColored(kWarn, "cancelling %s: the engine ends its current step, then it is undone", running.c_str());
    } else if (!running.empty()) {
      ImGui::TextColored(kWarn, "working: %s ...", running.c_str());
      if (cancellable) {
        ImGui::SameLine();
        if (ImGui::SmallButton("Cancel (Esc)")) cancel_job();
      }
    } else {
      ImGui::TextUnformatted(hint);
    }
    ImGui::End();
  }
  // Thickness next to the cursor.
  if (state_.hover_valid && state_.mouse_in_view && !state_.orbiting && !state_.panning &&
      state_.view.color == ColorMode::Thickness) {
    ImGui::SetNextWindowPos(ImVec2(io.MousePos.x + 18.0f, io.MousePos.y + 14.0f), ImGuiCond_Always);
    ImGui::SetNextWindowBgAlpha(0.75f);
    ImGui::Begin("##cursor", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs);
    ImGui::Text("%.2f mm", state_.hover_thickness);
    ImGui::End();
  }
}

void App::draw_labels() {
  const DesignSnapshot& d = *state_.design;
  if (!state_.view.show_labels || !d.has_tooth) return;
  ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplayFramebufferScale.x > 0 ? io.DisplayFramebufferScale.x : 1.0f;
  const float sy = io.DisplayFramebufferScale.y > 0 ? io.DisplayFramebufferScale.y : 1.0f;
  ImDrawList* dl = ImGui::GetBackgroundDrawList();  // over the 3D view, under the panels
  ImFont* font = ImGui::GetFont();
  const float size = ImGui::GetFontSize() * 1.35f;
  // A letter beside a world point (offset right and up), on a dark halo so it reads on any colour.
  auto label = [&](const glm::vec3& world, const char* text, const glm::vec3& colour) {
    const glm::vec3 p = camera_.project(world);  // view pixels (framebuffer), depth in z
    if (p.z < 0.0f || p.z > 1.0f) return;
    const ImVec2 at((static_cast<float>(state_.view_x) + p.x) / sx + 7.0f * state_.ui_scale,
                    (static_cast<float>(state_.view_y) + p.y) / sy - size - 2.0f * state_.ui_scale);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        dl->AddText(font, size, ImVec2(at.x + 1.5f * dx, at.y + 1.5f * dy), IM_COL32(0, 0, 0, 220), text);
    dl->AddText(font, size, at, to_u32(colour), text);
  };
  if (state_.view.show_landmarks || state_.tool == Tool::PickLandmark) {
    const glm::vec3 colours[4] = {
        {1.0f, 0.45f, 0.40f}, {0.45f, 0.65f, 1.0f}, {0.40f, 0.90f, 0.50f}, {1.0f, 0.88f, 0.30f}};
    const char* names[4] = {"A", "B", "C", "D"};
    for (int i = 0; i < 4; ++i) {
      const auto& lm = d.landmarks[static_cast<std::size_t>(i)];
      if (lm) label(viewer::to_glm(lm->point), names[i], colours[i]);
    }
  }
  if (state_.view.show_frame && d.has_frame) {
    const Vec3 e = d.box.extent();
    const float len = 0.6f * static_cast<float>(std::max({e.x(), e.y(), e.z()}));
    const glm::vec3 o = viewer::to_glm(d.frame.origin);
    label(o + len * viewer::to_glm(d.frame.x), "X", {1.0f, 0.35f, 0.30f});
    label(o + len * viewer::to_glm(d.frame.y), "Y", {0.35f, 0.95f, 0.40f});
    label(o + len * viewer::to_glm(d.frame.z), "Z", {0.40f, 0.60f, 1.0f});
    label(o, "O", {1.0f, 1.0f, 1.0f});
  }
}

void App::draw_figure_legend() {
  const DesignSnapshot& d = *state_.design;
  const float s = state_.ui_scale;
  // Bottom left: the tooth sits in the middle of the view, the legend below its box's corner.
  ImGui::SetNextWindowPos(ImVec2(10.0f * s, ImGui::GetIO().DisplaySize.y - 10.0f * s), ImGuiCond_Always,
                          ImVec2(0.0f, 1.0f));
  ImGui::SetNextWindowBgAlpha(0.78f);
  ImGui::Begin("##legend", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove |
                   ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs);
  ImGui::Text("%s, %s view", d.has_tooth ? d.tooth_name.c_str() : "no tooth", state_.options.start_view.c_str());
  ImDrawList* dl = ImGui::GetWindowDrawList();
  auto swatch = [&](const glm::vec3& c, const char* text) {
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float h = ImGui::GetTextLineHeight();
    dl->AddRectFilled(ImVec2(p.x, p.y + 0.15f * h), ImVec2(p.x + 1.4f * h, p.y + 0.85f * h), to_u32(c));
    ImGui::Dummy(ImVec2(1.6f * h, h));
    ImGui::SameLine();
    ImGui::TextUnformatted(text);
  };
  if (state_.view.color == ColorMode::Regions && d.has_frame) {
    int occ = 0, margin = 0;
    for (auto v : d.occlusal) occ += v;
    for (auto v : d.margin) margin += v == 1 ? 1 : 0;
    char b[96];
    std::snprintf(b, sizeof b, "occlusal (ray leaves the top face): %d", occ);
    swatch({0.97f, 0.78f, 0.45f}, b);
    std::snprintf(b, sizeof b, "axial (ray leaves a side face): %d", static_cast<int>(d.occlusal.size()) - occ);
    swatch({0.58f, 0.76f, 0.96f}, b);
    std::snprintf(b, sizeof b, "margin band (within %.1f mm of the margin): %d", d.params.margin_band, margin);
    swatch({0.62f, 0.62f, 0.62f}, b);
  }
  if (state_.view.show_frame && d.has_frame) {
    ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.30f, 1), "X = AB");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.35f, 0.95f, 0.40f, 1), "Y = Z x X");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.40f, 0.60f, 1.0f, 1), "Z = AB x CD (occlusal)");
    ImGui::SameLine();
    ImGui::TextUnformatted(" O origin");
  }
  if (state_.view.show_box && d.has_frame) {
    const Vec3 e = d.box.extent();
    ImGui::TextColored(ImVec4(1.0f, 1.0f, 0.6f, 1), "local bounding box %.1f x %.1f x %.1f mm", e.x(), e.y(), e.z());
  }
  if (state_.view.show_landmarks && d.has_landmarks) {
    ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.40f, 1), "A buccal");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.45f, 0.65f, 1.0f, 1), "B lingual");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(0.40f, 0.90f, 0.50f, 1), "C mesial");
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1.0f, 0.88f, 0.30f, 1), "D distal");
  }
  if (state_.view.section && d.has_frame) {
    char b[128];
    std::snprintf(b, sizeof b, "%s section %.2f mm from O: the abutment's outline",
                  state_.view.section_axis == 0 ? "mesio-distal" : "bucco-lingual", state_.view.section_offset);
    swatch({0.10f, 0.95f, 0.95f}, b);
  }
  if (state_.view.show_undercuts && undercuts_serial_ >= 0) {
    char b[128];
    std::snprintf(b, sizeof b, "abutment undercut along Z, just under the widest part (%.1f of %.1f mm2)",
                  undercuts_.undercut_area, undercuts_.area);
    swatch(viewer::kShallowUndercutColor, b);
    std::snprintf(b, sizeof b, "undercut 0.5 mm deep or more (deepest %.2f mm)", undercuts_.max_depth);
    swatch(viewer::kDeepUndercutColor, b);
  }
  ImGui::End();
}

void App::draw_modals() {
  // After a crash or kill: restore the autosaved design? (recovery.h)
  apply_recovery(recovery_.draw_dialog());

  // Errors, one at a time.
  if (!state_.modal_errors.empty() && !ImGui::IsPopupOpen("Problem")) ImGui::OpenPopup("Problem");
  ImGui::SetNextWindowSizeConstraints(ImVec2(360, 0), ImVec2(720, 600));
  if (ImGui::BeginPopupModal("Problem", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    if (!state_.modal_errors.empty()) {
      const JobError& e = state_.modal_errors.front();
      ImGui::TextColored(kBad, "%s failed", e.label.c_str());
      ImGui::PushTextWrapPos(680.0f);
      ImGui::TextUnformatted(e.message.c_str());
      ImGui::PopTextWrapPos();
      ImGui::TextColored(kDim, "The design was left as it was.");
    }
    if (ImGui::Button("OK (Enter)", ImVec2(120, 0)) && !state_.modal_errors.empty()) state_.modal_errors.pop_front();
    if (state_.modal_errors.empty()) ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }

  // Quit with unsaved changes.
  if (state_.quit_requested) {
    state_.quit_requested = false;
    if (state_.design->modified) {
      state_.quit_confirm_open = true;
      ImGui::OpenPopup("Unsaved changes");
    } else {
      state_.quit_now = true;
    }
  }
  if (ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::TextUnformatted("The design has changes that are not saved in a session.");
    ImGui::TextColored(kDim, "Ctrl+Q again quits without saving.");
    if (ImGui::Button("Save and quit")) {
      const std::string path = state_.session_path.empty() ? std::string("design.session.json") : state_.session_path;
      save_session(path);
      worker_.wait_idle();
      state_.quit_now = state_.modal_errors.empty() && worker_.take_errors().empty();
      state_.quit_confirm_open = false;
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Quit without saving")) {
      state_.quit_now = true;
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(GLFW_KEY_ESCAPE, false) || state_.quit_cancel) {
      state_.quit_cancel = false;
      state_.quit_confirm_open = false;
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  // Help.
  if (state_.show_help) {
    ImGui::SetNextWindowSize(ImVec2(560, 520), ImGuiCond_FirstUseEver);
    ImGui::Begin("Keyboard and mouse", &state_.show_help);
    const char* rows[][2] = {
        {"Left drag (background)", "orbit"},
        {"Left drag (crown, drag tool)", "move the crown in the view plane; the abutment follows"},
        {"Left click (picking)", "pick the landmark being asked for (SEF, 2 mm)"},
        {"Middle / right drag", "pan"},
        {"Wheel", "zoom toward the cursor"},
        {"1 2 3 4 5", "occlusal, buccal, lingual, mesial, distal view"},
        {"F", "fit to view"},
        {"P", "perspective / orthographic"},
        {"A", "automatic landmarks"},
        {"G", "generate / regenerate the abutment"},
        {"U", "which too-thick vertices no abutment could fix"},
        {"D", "drag tool on/off"},
        {"N / Esc", "navigate (Esc also cancels a drag)"},
        {"[ ]", "brush radius -/+ 0.25 mm"},
        {"H / R", "thickness heatmap / classes colouring"},
        {"T", "translucent crown"},
        {"I", "undercuts of the abutment along Z (through a translucent crown)"},
        {"C", "section through the frame's origin on/off (step 5 moves it)"},
        {"W / L", "wireframe / crown lattice"},
        {"Ctrl+Z", "undo"},
        {"Ctrl+Shift+Z, Ctrl+Y", "redo"},
        {"Ctrl+O / Ctrl+S", "open tooth / save session"},
        {"Ctrl+Shift+O", "open session"},
        {"Ctrl+E", "export (to --export-dir or a chosen folder)"},
        {"F12", "screenshot"},
        {"Ctrl+Q", "quit (asks when there are unsaved changes)"},
    };
    if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg | ImGuiTableFlags_Borders)) {
      for (const auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[0]);
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[1]);
      }
      ImGui::EndTable();
    }
    ImGui::End();
  }
}

}  // namespace crownlink::app
