#pragma once
/// @file mesh_io.h
/// Reading and writing meshes. Formats: STL (binary, ASCII), PLY (binary little/big endian, ASCII), OBJ.
/// The readers never trust their input: every malformed file throws InputError with a specific one-line
/// message that names the file, says what is wrong and what to do. After parsing, the mesh is cleaned
/// (STL corners welded, zero-area faces dropped, non-manifold elements repaired where safe, the largest
/// component kept, orientation made consistent and outward) and every change is reported in warnings.
/// The formats, messages and repairs are listed in docs/file-formats.md.
#include <crownlink/mesh/tri_mesh.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace crownlink {

/// Options of read_mesh. Defaults suit a technician's tooth file.
struct ReadOptions {
  bool keep_largest_component = true;  ///< drop all but the component with most faces (told in warnings)
  bool repair_non_manifold = true;     ///< split non-manifold vertices / drop faces on non-manifold edges
  double weld_tolerance = 0.0;         ///< STL: corners closer than this (mm) are one vertex; 0 = exact.
                                       ///< PLY/OBJ: > 0 also welds their vertices (0 = keep them as given)
  bool fix_orientation = true;         ///< flip faces to agree with their neighbours; flip inward meshes
  std::uint64_t max_file_bytes = std::uint64_t{2} << 30;  ///< larger files are rejected (2 GiB)
};

/// What read_mesh returns: the cleaned mesh and one line per thing it changed or doubts.
struct ReadResult {
  TriMesh mesh;
  std::vector<std::string> warnings;
  std::string format;  ///< "stl-binary", "stl-ascii", "ply-binary", "ply-ascii", "obj"
};

/// Reads FILE (format from the extension, .stl/.ply/.obj, case-insensitive).
/// @throws InputError for a missing/unreadable file, unknown extension, malformed content, no faces.
ReadResult read_mesh(const std::string& path, const ReadOptions& options = {});

/// Same as read_mesh on bytes already in memory (fuzzers, tests). `name` is used in messages and its
/// extension selects the format.
ReadResult read_mesh_from_memory(std::string_view data, const std::string& name, const ReadOptions& options = {});

/// Writes binary STL (mm) atomically: a temporary file beside `path`, fsync, rename.
/// 80-byte header, per-face normals computed from the vertices, float32 coordinates.
/// @throws IoError when the file cannot be written; the previous file at `path` is then untouched.
/// @throws InputError when a face indexes a vertex that does not exist.
void write_stl(const TriMesh& mesh, const std::string& path);

/// Writes binary little-endian PLY (mm; double coordinates, so it round-trips exactly), atomically like
/// write_stl.
void write_ply(const TriMesh& mesh, const std::string& path);

/// Writes by extension (.stl or .ply, case-insensitive). @throws InputError for any other extension.
void write_mesh(const TriMesh& mesh, const std::string& path);

/// The format parsers, before any cleaning (exposed for tests and fuzzers). `name` appears in messages.
/// Each throws InputError for malformed data; the result may still hold degenerate or non-manifold faces.
namespace mesh_parsers {

/// A parsed file: vertices and triangles as stored (polygons fan-triangulated), plus parser warnings.
struct ParsedMesh {
  TriMesh mesh;
  std::vector<std::string> warnings;
  std::string format;
};

/// Binary or ASCII STL (detected from the content); corners are not welded yet (3 vertices per face).
ParsedMesh parse_stl(std::string_view data, const std::string& name);
/// PLY: ascii, binary_little_endian, binary_big_endian.
ParsedMesh parse_ply(std::string_view data, const std::string& name);
/// Wavefront OBJ: v and f lines (v, v/vt, v//vn, v/vt/vn, negative indices).
ParsedMesh parse_obj(std::string_view data, const std::string& name);

}  // namespace mesh_parsers

}  // namespace crownlink
