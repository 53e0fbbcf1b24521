/// @file fuzz_stl.cpp
/// libFuzzer entry point for the STL reader: read_mesh_from_memory on "fuzz.stl" (parse, then the
/// whole cleaning pipeline). Any input must either read or throw InputError; a mesh that reads must have
/// faces that index existing vertices.
/// Seed corpus: tests/fuzz/corpus/stl/.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  crownlink::ReadOptions options;
  options.max_file_bytes = 1u << 20;
  try {
    const crownlink::ReadResult result = crownlink::read_mesh_from_memory(bytes, "fuzz.stl", options);
    for (const crownlink::Triangle& f : result.mesh.faces) {
      for (int v : f) {
        if (v < 0 || v >= result.mesh.num_vertices()) {
          std::fprintf(stderr, "fuzz_stl: a face indexes missing vertex %d\n", v);
          std::abort();
        }
      }
    }
  } catch (const crownlink::InputError&) {
    return 0;  // rejected input is fine; any other exception escapes and is reported
  }
  return 0;
}
