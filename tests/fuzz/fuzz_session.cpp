/// @file fuzz_session.cpp
/// libFuzzer entry point for session files: the input is written to a temporary file and loaded with
/// DesignSession::load, which must either succeed or throw InputError. Sessions embed meshes and may
/// rerun the design, so keep inputs small (the seeds in tests/fuzz/corpus/session/ are tiny).
#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_session.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace {

/// One temporary file per process, removed at exit.
const std::string& temp_path() {
  static const std::string path = [] {
    std::string p =
        (std::filesystem::temp_directory_path() / ("crownlink-fuzz-session-" + std::to_string(::getpid()) + ".json"))
            .string();
    std::atexit([] { std::remove(temp_path().c_str()); });
    return p;
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = temp_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  try {
    crownlink::DesignSession session;
    session.load(path);
  } catch (const crownlink::InputError&) {
    return 0;
  }
  return 0;
}
