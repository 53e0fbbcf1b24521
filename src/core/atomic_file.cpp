#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace crownlink {
namespace {

std::string os_reason() {
  return std::strerror(errno);
}

/// Writes all of `data` to `fd`, retrying short writes and EINTR.
bool write_all(int fd, std::string_view data) {
  const char* p = data.data();
  size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

void write_file_atomically(const std::string& path, std::string_view contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::random_device rd;
  std::string tmp_name = target.filename().string();
  tmp_name.insert(0, 1, '.');
  tmp_name += ".tmp-";
  tmp_name += std::to_string(rd());
  const std::string tmp = (dir / tmp_name).string();

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError("cannot write " + path + ": " + os_reason() + " (the previous file, if any, is unchanged)");
  if (!write_all(fd, contents) || ::fsync(fd) != 0) {
    const std::string reason = os_reason();
    ::close(fd);
    ::unlink(tmp.c_str());
    throw IoError("cannot write " + path + ": " + reason + " (the previous file, if any, is unchanged)");
  }
  if (::close(fd) != 0) {
    const std::string reason = os_reason();
    ::unlink(tmp.c_str());
    throw IoError("cannot write " + path + ": " + reason + " (the previous file, if any, is unchanged)");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = os_reason();
    ::unlink(tmp.c_str());
    throw IoError("cannot write " + path + ": " + reason + " (the previous file, if any, is unchanged)");
  }
  // Make the rename itself durable.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading (" + os_reason() + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error (" + os_reason() + ")");
  return ss.str();
}

}  // namespace crownlink
