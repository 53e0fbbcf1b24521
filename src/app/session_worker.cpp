#include "session_worker.h"

#include <crownlink/viewer/mesh_arrays.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <limits>

#if defined(__linux__)
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace crownlink::app {

namespace {

std::vector<glm::vec3> to_glm_points(const std::vector<Vec3>& v) {
  std::vector<glm::vec3> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(viewer::to_glm(p));
  return out;
}

}  // namespace

SessionWorker::SessionWorker() : snapshot_(std::make_shared<DesignSnapshot>()) {
  thread_ = std::thread([this] { run(); });
}

SessionWorker::~SessionWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    queue_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SessionWorker::submit(std::string label, Job job, bool topology, bool modal, bool cancellable) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Item item;
    item.label = std::move(label);
    item.job = std::move(job);
    item.topology = topology;
    item.modal = modal;
    item.cancellable = cancellable;
    queue_.push_back(std::move(item));
  }
  cv_.notify_one();
}

void SessionWorker::submit_drag_update(const Vec3& displacement) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!queue_.empty() && queue_.back().is_drag_update) {
      queue_.back().displacement = displacement;
      ++drag_coalesced_;
    } else {
      Item item;
      item.label = "drag";
      item.is_drag_update = true;
      item.displacement = displacement;
      item.modal = false;
      queue_.push_back(std::move(item));
    }
  }
  cv_.notify_one();
}

bool SessionWorker::cancel() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!running_job_ || !running_cancellable_ || cancel_requested_) return false;
  cancel_requested_ = true;
  queue_.clear();
  return true;
}

bool SessionWorker::can_cancel() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_job_ && running_cancellable_ && !cancel_requested_;
}

bool SessionWorker::cancelling() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_job_ && cancel_requested_;
}

bool SessionWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_job_ || !queue_.empty();
}

std::string SessionWorker::running_label() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_job_) return running_label_;
  if (!queue_.empty()) return queue_.front().label;
  return {};
}

void SessionWorker::wait_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_cv_.wait(lock, [this] { return (!running_job_ && queue_.empty()) || stop_; });
}

std::shared_ptr<const DesignSnapshot> SessionWorker::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

std::vector<JobError> SessionWorker::take_errors() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<JobError> e;
  e.swap(errors_);
  return e;
}

double SessionWorker::last_drag_update_ms() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_drag_ms_;
}

void SessionWorker::set_after_job(AfterJob hook) {
  std::lock_guard<std::mutex> lock(mutex_);
  after_job_ = std::move(hook);
}

long long SessionWorker::drag_updates_done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return drag_done_;
}

long long SessionWorker::drag_updates_coalesced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return drag_coalesced_;
}

void SessionWorker::run() {
#if defined(__linux__)
  // The engine (and the threads it starts, which inherit this) yields to the render thread, so the view
  // stays fluid while a drag is computed on a machine with few cores.
  setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 5);
#endif
  for (;;) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      item = std::move(queue_.front());
      queue_.pop_front();
      running_job_ = true;
      running_cancellable_ = item.cancellable;
      cancel_requested_ = false;
      running_label_ = item.label;
    }
    std::string error;
    const int position_before = session_.has_tooth() ? session_.history_position() : 0;
    const long long revision_before = session_.revision();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      if (item.is_drag_update) {
        if (session_.dragging()) session_.update_drag(item.displacement);
      } else if (item.job) {
        item.job(session_);
      }
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "unknown error";
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    bool cancelled = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      cancelled = cancel_requested_;
    }
    if (cancelled) {
      // Back to where the job started: its steps undone (they stay as redo until the next change). A
      // cancelled job's own failure is of no interest.
      error.clear();
      try {
        if (session_.dragging()) session_.cancel_drag();
        while (session_.history_position() > position_before && session_.can_undo()) session_.undo();
      } catch (const std::exception& e) {
        error = std::string("undoing the cancelled job failed: ") + e.what();
      }
    }
    AfterJob after;
    bool more_queued = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      after = after_job_;
      more_queued = !queue_.empty();
    }
    if (after) {
      try {
        after(session_, more_queued);
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    }
    try {
      // A cancelled job that left nothing changed publishes nothing new.
      if (!cancelled || session_.revision() != revision_before) publish(item.topology);
    } catch (const std::exception& e) {
      if (error.empty()) error = std::string("reading the design failed: ") + e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (item.is_drag_update) {
        last_drag_ms_ = ms;
        ++drag_done_;
      }
      if (!error.empty()) errors_.push_back({item.label, error, item.modal});
      if (cancelled) errors_.push_back({item.label, "cancelled; the design is as it was", false});
      running_job_ = false;
      running_cancellable_ = false;
      cancel_requested_ = false;
      running_label_.clear();
    }
    idle_cv_.notify_all();
  }
}

void SessionWorker::publish(bool topology) {
  auto snap = std::make_shared<DesignSnapshot>();
  const DesignSession& s = session_;
  std::shared_ptr<const DesignSnapshot> previous = snapshot();
  snap->serial = ++serial_;
  snap->revision = s.revision();
  snap->has_tooth = s.has_tooth();
  if (snap->has_tooth) {
    snap->tooth_name = s.tooth_name();
    snap->has_landmarks = s.has_landmarks();
    snap->has_frame = s.has_frame();
    snap->has_abutment = s.has_abutment();
    snap->dragging = s.dragging();
    snap->modified = s.modified();
    snap->can_undo = s.can_undo();
    snap->can_redo = s.can_redo();
    snap->frame_z_flipped = s.frame_z_flipped();

    // Before any design step the crown is the tooth (some engine versions leave crown() empty then).
    const TriMesh& crown = s.crown().vertices.empty() ? s.tooth() : s.crown();
    const bool topology_changed = topology || previous->indices == nullptr || crown.faces.size() != last_face_count_ ||
                                  crown.vertices.size() != last_vertex_count_;
    if (topology_changed) {
      ++topology_serial_;
      snap->indices = std::make_shared<const std::vector<std::uint32_t>>(viewer::to_indices(crown));
      last_face_count_ = crown.faces.size();
      last_vertex_count_ = crown.vertices.size();
    } else {
      snap->indices = previous->indices;
    }
    snap->topology_serial = topology_serial_;
    snap->crown_positions = viewer::to_positions(crown);
    snap->crown_normals = viewer::compute_vertex_normals(snap->crown_positions, *snap->indices);
    if (snap->has_abutment) {
      const TriMesh& ab = s.abutment();
      if (ab.vertices.size() == crown.vertices.size()) {
        snap->abutment_positions = viewer::to_positions(ab);
        snap->abutment_normals = viewer::compute_vertex_normals(snap->abutment_positions, *snap->indices);
      }
      const ThicknessField& t = s.thickness();
      snap->thickness.assign(crown.vertices.size(), std::numeric_limits<float>::quiet_NaN());
      for (std::size_t i = 0; i < t.value.size() && i < snap->thickness.size(); ++i) {
        snap->thickness[i] = static_cast<float>(t.value[i]);
      }
      snap->report = s.thickness_report();
      snap->forced = s.forced_too_thick_if_known();
      snap->timings = s.last_timings();
    }
    for (int i = 0; i < 4; ++i) snap->landmarks[static_cast<std::size_t>(i)] = s.landmark(static_cast<char>('A' + i));
    if (snap->has_frame) {
      snap->frame = s.frame();
      snap->box = s.box();
      snap->frame_notes = s.frame_notes();
      const RegionLabels& labels = s.labels();
      snap->occlusal.resize(labels.region.size());
      for (std::size_t i = 0; i < labels.region.size(); ++i) {
        snap->occlusal[i] = labels.region[i] == Region::Occlusal ? 1 : 0;
      }
      snap->margin.assign(labels.region.size(), 0);
      for (std::size_t i = 0; i < labels.region.size(); ++i) {
        const bool band = i < labels.in_margin_band.size() && labels.in_margin_band[i] != 0;
        snap->margin[i] = band ? 1 : labels.judged_apart(i) ? 2 : 0;
      }
      snap->lattice_points = to_glm_points(s.crown_lattice_points());
      snap->lattice_cells = s.crown_lattice_cells();
    }
    snap->params = s.params();
    snap->warnings = s.warnings();
    snap->all_warnings = s.all_warnings();
    snap->history = s.history();
    snap->history_position = s.history_position();
  } else {
    snap->topology_serial = topology_serial_;
    snap->params = s.params();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  snapshot_ = std::move(snap);
}

}  // namespace crownlink::app
