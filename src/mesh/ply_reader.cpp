// PLY parser (interim: full parser follows in the next commit).
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>

namespace crownlink::mesh_parsers {
ParsedMesh parse_ply(std::string_view, const std::string& name) {
  throw InputError(name + ": PLY reading is not implemented yet in this build");
}
ParsedMesh parse_obj(std::string_view, const std::string& name) {
  throw InputError(name + ": OBJ reading is not implemented yet in this build");
}
}  // namespace crownlink::mesh_parsers
