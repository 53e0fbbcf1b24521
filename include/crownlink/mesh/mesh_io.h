#pragma once
/// @file mesh_io.h
/// Reading and writing meshes. Formats: STL (binary, ASCII), PLY (binary little/big endian, ASCII), OBJ.
/// The readers never trust their input: every malformed file throws InputError with a specific message.
/// After parsing, the mesh is cleaned (STL corners welded, zero-area faces dropped, non-manifold
/// elements repaired where safe, the largest component kept) and every change is reported in warnings.
#include <crownlink/mesh/tri_mesh.h>

#include <string>
#include <vector>

namespace crownlink {

/// Options of read_mesh. Defaults suit a technician's tooth file.
struct ReadOptions {
  bool keep_largest_component = true;  ///< drop all but the component with most faces (told in warnings)
  bool repair_non_manifold = true;     ///< split non-manifold vertices / drop faces on non-manifold edges
  double weld_tolerance = 0.0;         ///< STL: corners closer than this (mm) are one vertex; 0 = exact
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

/// Writes binary STL (mm) atomically: a temporary file beside `path`, fsync, rename.
/// @throws IoError when the file cannot be written; the previous file at `path` is then untouched.
void write_stl(const TriMesh& mesh, const std::string& path);

/// Writes binary little-endian PLY (mm), atomically like write_stl.
void write_ply(const TriMesh& mesh, const std::string& path);

/// Writes by extension (.stl or .ply). @throws InputError for any other extension.
void write_mesh(const TriMesh& mesh, const std::string& path);

}  // namespace crownlink
