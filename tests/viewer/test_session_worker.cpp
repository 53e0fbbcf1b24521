// The GUI's engine thread (src/app/session_worker.h), which needs no window: drag updates queued while
// the engine is busy are merged into the newest, and only a cancellable job can be cancelled.
#include <gtest/gtest.h>

#include <future>
#include <memory>
#include <string>
#include <vector>

#include "session_worker.h"

using namespace crownlink;
using crownlink::app::SessionWorker;

namespace {

/// Submits a job that runs until `release` is set, and waits until it has started.
void submit_blocking(SessionWorker& worker, const std::shared_future<void>& release, bool cancellable) {
  // Shared with the job: the worker may still be inside set_value() when this function returns.
  auto started = std::make_shared<std::promise<void>>();
  std::future<void> running = started->get_future();
  worker.submit(
      "block",
      [release, started](DesignSession&) {
        started->set_value();
        release.wait();
      },
      false, false, cancellable);
  running.wait();
}

}  // namespace

TEST(SessionWorker, DragUpdatesQueuedWhileTheEngineIsBusyAreMergedIntoTheNewest) {
  SessionWorker worker;
  std::promise<void> release;
  submit_blocking(worker, release.get_future().share(), false);
  for (int k = 1; k <= 5; ++k) worker.submit_drag_update(Vec3(0.1 * k, 0, 0));
  EXPECT_EQ(worker.drag_updates_coalesced(), 4);  // one update left in the queue, the newest
  release.set_value();
  worker.wait_idle();
  EXPECT_EQ(worker.drag_updates_done(), 1);
  worker.submit_drag_update(Vec3(0.1, 0, 0));  // an idle engine: nothing to merge with
  worker.wait_idle();
  EXPECT_EQ(worker.drag_updates_done(), 2);
  EXPECT_EQ(worker.drag_updates_coalesced(), 4);
}

TEST(SessionWorker, OnlyACancellableJobCanBeCancelled) {
  SessionWorker worker;
  {
    std::promise<void> release;
    submit_blocking(worker, release.get_future().share(), false);  // e.g. loading a file
    EXPECT_FALSE(worker.can_cancel());
    EXPECT_FALSE(worker.cancel());
    EXPECT_FALSE(worker.cancelling());
    release.set_value();
    worker.wait_idle();
    EXPECT_TRUE(worker.take_errors().empty());
  }
  {
    std::promise<void> release;
    submit_blocking(worker, release.get_future().share(), true);  // engine work on the design
    EXPECT_TRUE(worker.can_cancel());
    EXPECT_TRUE(worker.cancel());
    EXPECT_TRUE(worker.cancelling());
    EXPECT_FALSE(worker.cancel());  // once
    release.set_value();
    worker.wait_idle();
    EXPECT_FALSE(worker.cancelling());
    const std::vector<app::JobError> errors = worker.take_errors();
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_EQ(errors[0].label, "block");
    EXPECT_NE(errors[0].message.find("cancelled"), std::string::npos);
  }
}
