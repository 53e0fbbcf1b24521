#pragma once
/// @file recovery.h
/// The GUI's autosave and crash recovery. After every job that changed the design (a committed step:
/// never during a drag) the worker thread writes the session, atomically, to this process's recovery
/// file `autosave-<pid>.json` in the recovery folder; a design equal to the last save needs none and its
/// file is removed. A clean quit removes it too, so a recovery file whose process is gone is a design
/// that a crash or a kill left unsaved. On start the newest such file is claimed (renamed to
/// `offer-<pid>.json`, so two programs starting together never offer the same one) and a modal asks
/// "Restore the unsaved design from <time>?": Restore loads it (the design then counts as unsaved, so
/// quitting still asks), Discard deletes it. Unanswered (the program quits first), it is offered again
/// on the next start.
///
/// The folder: $CROWNLINK_STATE_DIR when set (tests), else $XDG_STATE_HOME/crownlink/recovery, else
/// ~/.local/state/crownlink/recovery.
#include <array>
#include <mutex>
#include <string>
#include <vector>

#include "session_worker.h"

namespace crownlink::app {

/// How recovery behaves.
struct RecoveryOptions {
  std::string dir;      ///< the recovery folder; empty: recovery_dir()
  bool enabled = true;  ///< false: no autosave, no offer (--screenshot runs)
};

/// The recovery folder from the environment (see the file comment); "" when there is no home.
std::string recovery_dir();

/// What the restore dialog's user chose this frame.
enum class RecoveryChoice { None, Restore, Discard };

/// Autosave and restore; see the file comment. The autosave hook runs on the worker thread, the rest on
/// the UI thread.
class Recovery {
 public:
  /// Finds and claims an orphaned recovery file (the offer) and installs the autosave hook on `worker`.
  /// `worker` must outlive this object's use of it (declare the Recovery before the SessionWorker).
  void start(SessionWorker& worker, const RecoveryOptions& options = {});
  /// The autosave (worker thread): writes the session when it changed since the last autosave, is not
  /// mid-drag and no further job is queued (a burst of jobs is saved once, after the last).
  void after_job(const DesignSession& session, bool more_queued);

  /// True while the restore dialog waits for an answer.
  [[nodiscard]] bool offer_open() const;
  /// Draws the modal "Restore the unsaved design from <time>?" with Restore and Discard (UI thread,
  /// inside an ImGui frame) and returns the choice clicked this frame; the caller then calls restore()
  /// or discard().
  RecoveryChoice draw_dialog();
  /// Restores the offered design (queued on the worker; Enter in the dialog does the same).
  void restore();
  /// Deletes the offered design (Esc in the dialog does the same).
  void discard();
  /// A clean quit: no more autosaves, this process's recovery file removed (call after the last job).
  void clean_exit();

  /// The design revision last written to the recovery file (-1: none yet), for the status file.
  [[nodiscard]] long long autosaved_revision() const;
  /// Milliseconds the last autosave took (worker thread time).
  [[nodiscard]] double last_autosave_ms() const;
  /// Problems since the last call (a failed autosave, an unreadable offer), for the status bar.
  std::vector<std::string> take_messages();
  /// This process's recovery file.
  [[nodiscard]] const std::string& autosave_path() const { return autosave_path_; }
  /// The screen rectangle (x, y, w, h, ImGui coordinates) of the dialog's Restore button, when drawn.
  [[nodiscard]] std::array<float, 4> restore_button() const;

 private:
  SessionWorker* worker_ = nullptr;
  bool enabled_ = false;
  std::string dir_, autosave_path_;
  std::string offer_path_;  ///< claimed orphan ("" when none)
  std::string offer_time_;  ///< its modification time, local, "2026-12-13 14:02"
  bool offer_open_ = false;
  std::array<float, 4> restore_button_{0, 0, 0, 0};

  mutable std::mutex mutex_;  // guards the fields below (worker and UI thread)
  bool stopped_ = false;
  long long autosaved_revision_ = -1;
  long long last_seen_revision_ = -1;
  double last_ms_ = 0.0;
  std::vector<std::string> messages_;
};

}  // namespace crownlink::app
