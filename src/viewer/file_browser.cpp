#include <crownlink/viewer/file_browser.h>

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cctype>
#include <system_error>

namespace crownlink::viewer {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

bool FileBrowser::matches(const fs::path& path, const std::vector<std::string>& extensions) {
  if (extensions.empty()) return true;
  const std::string ext = lower(path.extension().string());
  return std::find(extensions.begin(), extensions.end(), ext) != extensions.end();
}

void FileBrowser::open(const std::string& title, Mode mode, std::vector<std::string> extensions,
                       const fs::path& start_dir, const std::string& default_name) {
  title_ = title;
  mode_ = mode;
  extensions_ = std::move(extensions);
  name_ = default_name;
  error_.clear();
  std::error_code ec;
  fs::path dir = start_dir.empty() ? fs::current_path(ec) : start_dir;
  if (!fs::is_directory(dir, ec)) dir = dir.parent_path();
  if (dir.empty() || !fs::is_directory(dir, ec)) dir = fs::current_path(ec);
  change_dir(dir);
  pending_open_ = true;
}

void FileBrowser::set_pinned(std::string heading, std::vector<fs::path> files) {
  pinned_heading_ = std::move(heading);
  pinned_ = std::move(files);
}

void FileBrowser::set_shortcuts(std::vector<Shortcut> shortcuts) {
  shortcuts_ = std::move(shortcuts);
}

void FileBrowser::change_dir(const fs::path& dir) {
  std::error_code ec;
  fs::path canonical = fs::weakly_canonical(dir, ec);
  dir_ = ec ? dir : canonical;
  dir_text_ = dir_.string();
  selected_ = -1;
  refresh();
}

void FileBrowser::refresh() {
  dirs_.clear();
  files_.clear();
  error_.clear();
  std::error_code ec;
  fs::directory_iterator it(dir_, fs::directory_options::skip_permission_denied, ec);
  if (ec) {
    error_ = "cannot list " + dir_.string() + ": " + ec.message();
    return;
  }
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    if (!name.empty() && name[0] == '.') continue;  // hidden
    std::error_code e2;
    if (entry.is_directory(e2)) {
      dirs_.push_back(entry.path());
    } else if (mode_ != Mode::SelectFolder && matches(entry.path(), extensions_)) {
      files_.push_back(entry.path());
    }
  }
  std::sort(dirs_.begin(), dirs_.end());
  std::sort(files_.begin(), files_.end());
}

std::optional<fs::path> FileBrowser::draw() {
  if (pending_open_) {
    ImGui::OpenPopup(title_.c_str());
    pending_open_ = false;
    open_ = true;
  }
  if (!open_) return std::nullopt;
  std::optional<fs::path> result;
  const ImVec2 center = ImGui::GetMainViewport()->GetCenter();
  ImGui::SetNextWindowPos(center, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(640, 480), ImGuiCond_Appearing);
  bool keep = true;
  if (ImGui::BeginPopupModal(title_.c_str(), &keep)) {
    // Folder line and navigation.
    if (ImGui::Button("Up") && dir_.has_parent_path()) change_dir(dir_.parent_path());
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputText("##dir", &dir_text_, ImGuiInputTextFlags_EnterReturnsTrue)) change_dir(dir_text_);
    if (!shortcuts_.empty()) {
      for (std::size_t i = 0; i < shortcuts_.size(); ++i) {
        if (i > 0) ImGui::SameLine();
        if (ImGui::SmallButton(shortcuts_[i].label.c_str())) change_dir(shortcuts_[i].path);
      }
    }
    const float footer = ImGui::GetFrameHeightWithSpacing() * 2.2f;
    ImGui::BeginChild("##list", ImVec2(0, -footer), true);
    if (!pinned_.empty() && mode_ == Mode::OpenFile) {
      ImGui::TextDisabled("%s", pinned_heading_.c_str());
      for (std::size_t i = 0; i < pinned_.size(); ++i) {
        ImGui::PushID(static_cast<int>(i) + 100000);
        const std::string label = "  " + pinned_[i].filename().string();
        if (ImGui::Selectable(label.c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) {
          name_ = pinned_[i].string();
          if (ImGui::IsMouseDoubleClicked(0)) result = pinned_[i];
        }
        ImGui::PopID();
      }
      ImGui::Separator();
    }
    if (!error_.empty()) ImGui::TextColored(ImVec4(1.0f, 0.4f, 0.3f, 1.0f), "%s", error_.c_str());
    fs::path enter;
    for (std::size_t i = 0; i < dirs_.size(); ++i) {
      ImGui::PushID(static_cast<int>(i));
      const std::string label = "[dir] " + dirs_[i].filename().string();
      if (ImGui::Selectable(label.c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) {
        if (mode_ == Mode::SelectFolder) name_ = dirs_[i].filename().string();
        if (ImGui::IsMouseDoubleClicked(0)) enter = dirs_[i];
      }
      ImGui::PopID();
    }
    for (std::size_t i = 0; i < files_.size(); ++i) {
      ImGui::PushID(static_cast<int>(i + dirs_.size()));
      const bool sel = selected_ == static_cast<int>(i);
      if (ImGui::Selectable(files_[i].filename().string().c_str(), sel, ImGuiSelectableFlags_AllowDoubleClick)) {
        selected_ = static_cast<int>(i);
        name_ = files_[i].filename().string();
        if (ImGui::IsMouseDoubleClicked(0)) result = files_[i];
      }
      ImGui::PopID();
    }
    ImGui::EndChild();
    if (!enter.empty()) change_dir(enter);

    ImGui::SetNextItemWidth(-160);
    // The name field has the keyboard when the dialog appears: type a name or a path, Enter.
    if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
    const char* name_label = mode_ == Mode::SelectFolder ? "folder" : "file";
    // Selected as a whole when it gets the keyboard: typing replaces the suggested name.
    const bool entered =
        ImGui::InputText(name_label, &name_, ImGuiInputTextFlags_EnterReturnsTrue | ImGuiInputTextFlags_AutoSelectAll);
    ImGui::SameLine();
    const char* ok_label = mode_ == Mode::OpenFile ? "Open" : mode_ == Mode::SaveFile ? "Save" : "Choose";
    if ((ImGui::Button(ok_label) || entered) && !result) {
      fs::path chosen = name_.empty() ? dir_ : (fs::path(name_).is_absolute() ? fs::path(name_) : dir_ / name_);
      std::error_code ec;
      if (mode_ == Mode::OpenFile && fs::is_directory(chosen, ec)) {
        change_dir(chosen);
      } else if (mode_ == Mode::SaveFile && !name_.empty() && chosen.extension().empty() && !extensions_.empty()) {
        chosen += extensions_.front();
        result = chosen;
      } else if (!name_.empty() || mode_ == Mode::SelectFolder) {
        result = chosen;
      }
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) keep = false;
    if (result || !keep) {
      ImGui::CloseCurrentPopup();
      open_ = false;
    }
    ImGui::EndPopup();
  } else {
    open_ = false;
  }
  return result;
}

}  // namespace crownlink::viewer
