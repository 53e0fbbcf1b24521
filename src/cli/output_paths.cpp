#include "output_paths.h"

#include <crownlink/core/exceptions.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <unistd.h>

namespace crownlink::cli {

void check_output_folder(const std::string& folder, const std::string& option, const std::string& instead) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (fs::path p = fs::absolute(folder, ec);; p = p.parent_path()) {
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st))
        throw InputError(option + ": " + p.string() + " is not a folder; choose another " + instead);
      if (::access(p.c_str(), W_OK | X_OK) != 0)
        throw InputError(option + ": cannot write in " + p.string() + " (" + std::strerror(errno) +
                         "); choose another " + instead);
      return;
    }
    if (p == p.parent_path()) return;  // nothing of it exists, not even the root: let the write say why
  }
}

void check_output_file(const std::string& path, const std::string& option, const char* example,
                       const std::string& instead) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(option + " " + path + " is a folder; give a file name such as " +
                     (std::filesystem::path(path) / example).string());
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  check_output_folder(parent.empty() ? "." : parent.string(), option + " " + path, instead);
}

void make_parent_folder(const std::string& path) {
  if (const auto parent = std::filesystem::path(path).parent_path(); !parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
  }
}

}  // namespace crownlink::cli
