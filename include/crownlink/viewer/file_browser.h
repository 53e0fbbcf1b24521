#pragma once
/// @file file_browser.h
/// A modal ImGui file browser on std::filesystem (no extra dependency): open a file, save a file or pick
/// a folder. Pinned files (e.g. the bundled tooth library) are listed first; shortcuts jump to folders.
/// All state lives in the object, which the application owns (one per dialog or shared).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace crownlink::viewer {

/// The file browser; call draw() every frame.
class FileBrowser {
 public:
  enum class Mode { OpenFile, SaveFile, SelectFolder };

  /// A named folder to jump to.
  struct Shortcut {
    std::string label;
    std::filesystem::path path;
  };

  /// Opens the dialog. `extensions` are lower-case with the dot (".stl"); empty = every file.
  /// `default_name` pre-fills the file name when saving.
  void open(const std::string& title, Mode mode, std::vector<std::string> extensions,
            const std::filesystem::path& start_dir, const std::string& default_name = "");
  /// Files listed above the folder's contents while the dialog is open (e.g. the bundled teeth).
  void set_pinned(std::string heading, std::vector<std::filesystem::path> files);
  void set_shortcuts(std::vector<Shortcut> shortcuts);

  /// Draws the dialog when open. Returns the chosen path once (the dialog then closes).
  std::optional<std::filesystem::path> draw();
  [[nodiscard]] bool is_open() const { return open_ || pending_open_; }
  /// An identifier the caller can use to know what the result is for.
  int purpose = 0;

  /// True when `path` has one of the extensions (case-insensitive); always true for an empty list.
  [[nodiscard]] static bool matches(const std::filesystem::path& path, const std::vector<std::string>& extensions);

 private:
  void refresh();
  void change_dir(const std::filesystem::path& dir);

  std::string title_;
  Mode mode_ = Mode::OpenFile;
  std::vector<std::string> extensions_;
  std::filesystem::path dir_;
  std::string dir_text_;
  std::string name_;
  std::string error_;
  std::vector<std::filesystem::path> dirs_, files_;
  std::string pinned_heading_;
  std::vector<std::filesystem::path> pinned_;
  std::vector<Shortcut> shortcuts_;
  int selected_ = -1;
  bool open_ = false;
  bool pending_open_ = false;
};

}  // namespace crownlink::viewer
