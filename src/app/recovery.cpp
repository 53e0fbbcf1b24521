// Autosave and crash recovery for the GUI; see recovery.h.
#include "recovery.h"

#include <imgui.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <signal.h>
#include <string_view>
#include <sys/stat.h>
#include <unistd.h>

namespace crownlink::app {

namespace fs = std::filesystem;

namespace {

/// The pid in "autosave-123.json" / "offer-123.json", or -1.
long pid_of(const std::string& filename) {
  const auto dash = filename.rfind('-');
  const auto dot = filename.rfind(".json");
  if (dash == std::string::npos || dot == std::string::npos || dot <= dash + 1 || dot + 5 != filename.size()) return -1;
  const std::string_view prefix(filename.data(), dash);
  if (prefix != "autosave" && prefix != "offer") return -1;
  long pid = 0;
  for (std::size_t i = dash + 1; i < dot; ++i) {
    if (filename[i] < '0' || filename[i] > '9') return -1;
    pid = pid * 10 + (filename[i] - '0');
    if (pid > 1L << 30) return -1;
  }
  return pid;
}

bool process_alive(long pid) {
  if (pid <= 0) return false;
  if (pid == static_cast<long>(::getpid())) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

std::string local_time_of(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "an unknown time";
  std::tm tm{};
  localtime_r(&st.st_mtime, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

}  // namespace

std::string recovery_dir() {
  if (const char* d = std::getenv("CROWNLINK_STATE_DIR"); d != nullptr && *d != '\0') return d;
  if (const char* x = std::getenv("XDG_STATE_HOME"); x != nullptr && *x != '\0') {
    return std::string(x) + "/crownlink/recovery";
  }
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0') {
    return std::string(h) + "/.local/state/crownlink/recovery";
  }
  return {};
}

void Recovery::start(SessionWorker& worker, const RecoveryOptions& options) {
  worker_ = &worker;
  dir_ = options.dir.empty() ? recovery_dir() : options.dir;
  enabled_ = options.enabled && !dir_.empty();
  if (!enabled_) return;
  const std::string me = std::to_string(::getpid());
  autosave_path_ = (fs::path(dir_) / ("autosave-" + me + ".json")).string();
  worker.set_after_job([this](const DesignSession& s, bool more) { after_job(s, more); });

  // The newest recovery file whose process is gone.
  std::error_code ec;
  std::string newest;
  fs::file_time_type newest_time{};
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    const long pid = pid_of(name);
    if (pid < 0 || process_alive(pid)) continue;
    std::error_code tec;
    const auto t = fs::last_write_time(e.path(), tec);
    if (tec) continue;
    if (newest.empty() || t > newest_time) {
      newest = e.path().string();
      newest_time = t;
    }
  }
  if (newest.empty()) return;
  // Claim it: a rename is atomic, so of two programs starting at once only one gets it.
  const std::string claimed = (fs::path(dir_) / ("offer-" + me + ".json")).string();
  if (::rename(newest.c_str(), claimed.c_str()) != 0) return;
  offer_path_ = claimed;
  offer_time_ = local_time_of(claimed);
  offer_open_ = true;
}

void Recovery::after_job(const DesignSession& s, bool more_queued) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopped_ || !enabled_) return;
  if (!s.has_tooth() || s.dragging() || more_queued) return;
  std::error_code ec;
  if (!s.modified()) {  // just saved or opened (a save keeps the revision): nothing to recover
    fs::remove(autosave_path_, ec);
    last_seen_revision_ = s.revision();
    return;
  }
  if (s.revision() == last_seen_revision_) return;
  last_seen_revision_ = s.revision();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    fs::create_directories(dir_, ec);
    s.save_copy(autosave_path_);
    autosaved_revision_ = s.revision();
    last_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  } catch (const std::exception& e) {
    messages_.push_back(std::string("autosave failed, the design is not protected against a crash: ") + e.what());
  }
}

bool Recovery::offer_open() const {
  return offer_open_;
}

RecoveryChoice Recovery::draw_dialog() {
  const char* title = "Recover design";
  if (!offer_open_) {
    // Answered by a key (restore() or discard() outside the dialog): close the ImGui popup too.
    if (ImGui::IsPopupOpen(title) && ImGui::BeginPopupModal(title, nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::CloseCurrentPopup();
      ImGui::EndPopup();
    }
    return RecoveryChoice::None;
  }
  if (!ImGui::IsPopupOpen(title)) ImGui::OpenPopup(title);
  ImGui::SetNextWindowPos(ImGui::GetMainViewport()->GetCenter(), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
  RecoveryChoice choice = RecoveryChoice::None;
  if (ImGui::BeginPopupModal(title, nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove)) {
    ImGui::Text("Restore the unsaved design from %s?", offer_time_.c_str());
    ImGui::TextColored(ImVec4(0.65f, 0.65f, 0.65f, 1.0f),
                       "CrownLink did not quit cleanly; this design was autosaved after its last step.");
    ImGui::TextColored(ImVec4(0.65f, 0.65f, 0.65f, 1.0f), "Discard deletes it for good.");
    ImGui::Spacing();
    if (ImGui::Button("Restore (Enter)", ImVec2(150, 0))) choice = RecoveryChoice::Restore;
    const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    restore_button_ = {lo.x, lo.y, hi.x - lo.x, hi.y - lo.y};
    ImGui::SameLine();
    if (ImGui::Button("Discard (Esc)", ImVec2(150, 0))) choice = RecoveryChoice::Discard;
    if (choice != RecoveryChoice::None) ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }
  return choice;
}

void Recovery::restore() {
  if (!offer_open_ || worker_ == nullptr) return;
  offer_open_ = false;
  const std::string offer = offer_path_;
  worker_->submit(
      "restore the unsaved design",
      [this, offer](DesignSession& s) {
        try {
          s.load(offer);
        } catch (...) {
          // Keep the bytes for a human, out of the way of the next start.
          std::error_code ec;
          fs::rename(offer, offer + ".unreadable", ec);
          throw;
        }
        s.mark_unsaved();  // never saved by the user: quitting must still ask
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (!stopped_) {
            s.save_copy(autosave_path_);  // protected again before the offer goes
            autosaved_revision_ = last_seen_revision_ = s.revision();
          }
        }
        std::error_code ec;
        fs::remove(offer, ec);
      },
      true, true);
}

void Recovery::discard() {
  if (!offer_open_) return;
  offer_open_ = false;
  std::error_code ec;
  fs::remove(offer_path_, ec);
}

void Recovery::clean_exit() {
  std::lock_guard<std::mutex> lock(mutex_);
  stopped_ = true;
  if (!enabled_) return;
  std::error_code ec;
  fs::remove(autosave_path_, ec);
}

long long Recovery::autosaved_revision() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return autosaved_revision_;
}

double Recovery::last_autosave_ms() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_ms_;
}

std::vector<std::string> Recovery::take_messages() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> m;
  m.swap(messages_);
  return m;
}

std::array<float, 4> Recovery::restore_button() const {
  return restore_button_;
}

}  // namespace crownlink::app
