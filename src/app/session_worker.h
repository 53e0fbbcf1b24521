#pragma once
/// @file session_worker.h
/// Runs the DesignSession on a worker thread so that the render thread never waits for the engine.
/// The UI submits jobs (lambdas on the session) in order; drag updates are coalesced so that only the
/// latest mouse position is computed. After every job the worker publishes an immutable snapshot of
/// everything the UI shows (meshes as float arrays, thickness, report, history, ...); the UI reads only
/// snapshots and never touches the session.
#include <crownlink/design/design_session.h>

#include <glm/glm.hpp>

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace crownlink::app {

/// What the UI shows of the design, copied out of the session after a job.
struct DesignSnapshot {
  long long revision = -1;        ///< DesignSession::revision()
  long long serial = 0;           ///< increases with every snapshot
  long long topology_serial = 0;  ///< increases when the triangles change (new tooth, loaded session)
  bool has_tooth = false, has_landmarks = false, has_frame = false, has_abutment = false;
  bool dragging = false, modified = false, can_undo = false, can_redo = false;
  bool frame_z_flipped = false;  ///< the user's Flip Z is in effect
  std::string tooth_name;

  std::shared_ptr<const std::vector<std::uint32_t>> indices;  ///< crown = abutment connectivity
  std::vector<glm::vec3> crown_positions, crown_normals;
  std::vector<glm::vec3> abutment_positions, abutment_normals;
  std::vector<float> thickness;        ///< per crown vertex, mm (NaN: not measured)
  std::vector<std::uint8_t> occlusal;  ///< per crown vertex: 1 occlusal, 0 axial (empty without frame)
  std::vector<std::uint8_t> margin;    ///< per crown vertex: 1 in the margin band, 2 in the transition band, else 0

  std::array<std::optional<LandmarkPick>, 4> landmarks;
  LocalFrame frame;
  LocalBox box;
  std::vector<std::string> frame_notes;
  DesignParams params;
  ThicknessReport report;
  /// The too-thick vertices no abutment keeping the minima could fix, once asked for (App::find_unavoidable).
  std::optional<ForcedTooThick> forced;
  StageTimings timings;
  std::vector<std::string> warnings;      ///< of the last operation
  std::vector<std::string> all_warnings;  ///< since the tooth was loaded
  std::vector<std::string> history;
  int history_position = 0;
  std::vector<glm::vec3> lattice_points;
  std::array<int, 3> lattice_cells{0, 0, 0};
};

/// A job that failed: its label and the exception's message.
struct JobError {
  std::string label;
  std::string message;
  bool modal = true;  ///< show in a modal dialog (e.g. a bad file) rather than in the warnings
};

/// The worker thread owning the session.
class SessionWorker {
 public:
  using Job = std::function<void(DesignSession&)>;

  SessionWorker();
  ~SessionWorker();  ///< finishes the running job, drops the rest, joins
  SessionWorker(const SessionWorker&) = delete;
  SessionWorker& operator=(const SessionWorker&) = delete;

  /// Queues a job. `topology` marks jobs that may replace the triangles (loading); `modal` says how a
  /// failure is shown; `cancellable` jobs (engine work on the current design: landmarks, abutment,
  /// the loop after a drag) can be cancelled with cancel().
  void submit(std::string label, Job job, bool topology = false, bool modal = true, bool cancellable = false);
  /// Cancels the running job when it is cancellable, and drops every queued job. The engine cannot be
  /// interrupted inside a step, so the running job finishes on the worker and is then undone (back to
  /// the history position it started at, a drag in progress abandoned); its result is never published.
  /// Returns false (and does nothing) when no cancellable job is running.
  bool cancel();
  /// True while a cancellable job runs and has not been cancelled yet.
  [[nodiscard]] bool can_cancel() const;
  /// True between cancel() and the end of the cancelled job.
  [[nodiscard]] bool cancelling() const;
  /// Queues a drag update; replaces a queued but not yet started update (coalescing).
  void submit_drag_update(const Vec3& displacement);
  /// True while jobs are queued or running.
  [[nodiscard]] bool busy() const;
  /// The label of the running job (empty when idle).
  [[nodiscard]] std::string running_label() const;
  /// Blocks until no job is queued or running.
  void wait_idle();
  /// The latest snapshot (never null).
  [[nodiscard]] std::shared_ptr<const DesignSnapshot> snapshot() const;
  /// Errors since the last call.
  std::vector<JobError> take_errors();
  /// Milliseconds of the last completed drag update (engine time, worker thread).
  [[nodiscard]] double last_drag_update_ms() const;
  /// Called on the worker thread after every job, before its snapshot is published, with the session
  /// and whether more jobs are queued (the GUI's autosave, src/app/recovery.h). Set it before submitting.
  using AfterJob = std::function<void(const DesignSession&, bool more_queued)>;
  void set_after_job(AfterJob hook);
  /// Number of drag updates computed and skipped (coalesced) since start.
  [[nodiscard]] long long drag_updates_done() const;
  [[nodiscard]] long long drag_updates_coalesced() const;

 private:
  struct Item {
    std::string label;
    Job job;
    bool topology = false;
    bool modal = true;
    bool cancellable = false;
    bool is_drag_update = false;
    Vec3 displacement = Vec3::Zero();
  };
  void run();
  void publish(bool topology);

  DesignSession session_;  // touched by the worker thread only (and before it starts)
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::condition_variable idle_cv_;
  std::deque<Item> queue_;
  bool running_job_ = false;
  bool running_cancellable_ = false;
  bool cancel_requested_ = false;
  std::string running_label_;
  bool stop_ = false;
  std::shared_ptr<const DesignSnapshot> snapshot_;
  std::vector<JobError> errors_;
  AfterJob after_job_;
  double last_drag_ms_ = 0.0;
  long long drag_done_ = 0, drag_coalesced_ = 0;
  long long serial_ = 0, topology_serial_ = 0;
  std::size_t last_face_count_ = 0, last_vertex_count_ = 0;
  std::thread thread_;
};

}  // namespace crownlink::app
