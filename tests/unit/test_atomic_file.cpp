// Interrupted writes: a write that fails midway (the file-size limit, like a full disk), a folder that
// is a file, a session save that fails. The previous file stays intact, nothing temporary is left, the
// error says so, and the design in memory is kept.
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_session.h>

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <vector>

#include "test_helpers.h"

namespace crownlink {
namespace {

/// While alive, files this process writes may grow to `bytes` at most: write() fails with EFBIG past
/// that (SIGXFSZ ignored), as it would on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit l = saved_;
    l.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &l) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = SIG_DFL;
  bool ok_ = false;
};

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

TEST(AtomicFile, WriteThatFailsMidwayKeepsThePreviousFile) {
  const std::string dir = test::temp_dir();
  const std::string path = dir + "/design.json";
  write_file_atomically(path, "the previous design");
  const std::string big(1 << 20, 'x');  // 1 MiB, four times the limit below: write() fails partway
  std::string message;
  {
    FileSizeLimit limit(rlim_t{256} * 1024);
    ASSERT_TRUE(limit.ok());
    try {
      write_file_atomically(path, big);
    } catch (const IoError& e) {
      message = e.what();
    }
  }
  EXPECT_EQ(message, "cannot write " + path + ": File too large (the previous file, if any, is unchanged)");
  EXPECT_EQ(read_file(path), "the previous design");
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"design.json"}) << "a temporary file was left behind";
  // Without the limit the same write goes through.
  write_file_atomically(path, big);
  EXPECT_EQ(read_file(path).size(), big.size());
}

TEST(AtomicFile, FolderThatIsAFileSaysSoAndWritesNothing) {
  const std::string dir = test::temp_dir();
  write_file_atomically(dir + "/plain", "a file, not a folder");
  const std::string path = dir + "/plain/design.json";
  try {
    write_file_atomically(path, "data");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + path + ": Not a directory (the previous file, if any, is unchanged)");
  }
  EXPECT_EQ(read_file(dir + "/plain"), "a file, not a folder");
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"plain"});
}

TEST(AtomicFile, FailedSessionSaveKeepsTheSavedFileAndTheDesign) {
  DesignSession s;
  s.set_tooth(test::hemisphere(8.0, 8, 32), "dome");
  const std::string dir = test::temp_dir();
  const std::string path = dir + "/dome.crownlink.json";
  s.save(path);
  const std::string saved = read_file(path);
  ASSERT_GT(saved.size(), 8192u);
  DesignParams p = s.params();
  p.cement_gap = 0.08;
  s.set_params(p);
  ASSERT_TRUE(s.modified());
  {
    FileSizeLimit limit(4096);
    ASSERT_TRUE(limit.ok());
    try {
      s.save(path);
      FAIL() << "no error";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()),
                "cannot write " + path + ": File too large (the previous file, if any, is unchanged)");
    }
  }
  EXPECT_EQ(read_file(path), saved);  // the last good save, byte for byte
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"dome.crownlink.json"});
  EXPECT_TRUE(s.modified());  // the design is kept and still unsaved
  EXPECT_DOUBLE_EQ(s.params().cement_gap, 0.08);
  DesignSession reopened;
  reopened.load(path);
  EXPECT_DOUBLE_EQ(reopened.params().cement_gap, DesignParams{}.cement_gap);
  s.save(path);  // and once the disk has room again, the save goes through
  EXPECT_FALSE(s.modified());
}

TEST(AtomicFile, SaveCopyWritesTheSessionButLeavesItModified) {
  DesignSession s;
  s.set_tooth(test::hemisphere(8.0, 8, 32), "dome");
  DesignParams p = s.params();
  p.cement_gap = 0.08;
  s.set_params(p);
  ASSERT_TRUE(s.modified());
  const std::string path = test::temp_dir() + "/recovery.json";
  s.save_copy(path);
  EXPECT_TRUE(s.modified());
  DesignSession t;
  t.load(path);
  EXPECT_DOUBLE_EQ(t.params().cement_gap, 0.08);
  EXPECT_FALSE(t.modified());
  t.mark_unsaved();
  EXPECT_TRUE(t.modified());
  t.save(path);
  EXPECT_FALSE(t.modified());
}

}  // namespace
}  // namespace crownlink
