// read_mesh: file checks, format dispatch and the cleaning pipeline; write_stl / write_ply / write_mesh.
// The parsers themselves are in stl_reader.cpp, ply_reader.cpp and obj_reader.cpp.
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_repair.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace crownlink {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string format_mm(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

/// "1000, 20, 4" (at most `limit` entries, then "...").
std::string list_counts(const std::vector<int>& counts, size_t limit = 5) {
  std::string s;
  for (size_t i = 0; i < counts.size() && i < limit; ++i) {
    if (i) s += ", ";
    s += std::to_string(counts[i]);
  }
  if (counts.size() > limit) s += ", ...";
  return s;
}

/// The unit check: a tooth is roughly 5 to 30 mm across.
void check_units(const TriMesh& mesh, const std::string& name, std::vector<std::string>& warnings) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double diag = (hi - lo).norm();
  auto plausible = [](double d) { return d >= 3.0 && d <= 100.0; };
  if (diag < 1.0) {
    std::string guess;
    if (plausible(diag * 1000.0))
      guess = "metres (scale by 1000 gives " + format_mm(diag * 1000.0) + " mm)";
    else if (plausible(diag * 25.4))  // every size centimetres would fit (0.3 to 1) fits inches first
      guess = "inches (scale by 25.4 gives " + format_mm(diag * 25.4) + " mm)";
    else
      guess = "metres or inches";
    warnings.push_back(name + ": the model is only " + format_mm(diag) +
                       " mm across (bounding-box diagonal); it is probably in " + guess +
                       " — CrownLink expects millimetres");
  } else if (diag > 200.0) {
    std::string guess;
    if (plausible(diag / 1000.0))
      guess = "micrometres (scale by 0.001 gives " + format_mm(diag / 1000.0) + " mm)";
    else if (plausible(diag / 25.4))
      guess = "units of 1/1000 inch or similar";
    else
      guess = "a full arch or another unit";
    warnings.push_back(name + ": the model is " + format_mm(diag) +
                       " mm across (bounding-box diagonal), too large for one tooth; it is probably " + guess +
                       " — CrownLink expects one tooth in millimetres");
  }
}

/// The cleaning pipeline shared by every format (see mesh_repair.h for the steps).
ReadResult clean(mesh_parsers::ParsedMesh parsed, const std::string& name, const ReadOptions& options) {
  ReadResult result;
  result.format = parsed.format;
  result.warnings = std::move(parsed.warnings);
  TriMesh& mesh = parsed.mesh;
  const bool is_stl = parsed.format.rfind("stl", 0) == 0;

  if (mesh.faces.empty()) {
    if (mesh.vertices.empty())
      throw InputError(name + ": the file holds no faces; CrownLink needs a triangle mesh — re-export the surface");
    throw InputError(name + ": the file has " + std::to_string(mesh.num_vertices()) +
                     " vertices but no faces (a point cloud?); CrownLink needs a triangle mesh — export the surface");
  }
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (!mesh.vertices[v].allFinite())
      throw InputError(name + ": vertex " + std::to_string(v) +
                       " has a non-finite coordinate (NaN or Inf); the file is corrupt — re-export it");

  if (!is_stl) {
    std::vector<char> used(mesh.vertices.size(), 0);
    for (const Triangle& f : mesh.faces)
      for (int c : f) used[c] = 1;
    const auto unused = std::count(used.begin(), used.end(), 0);
    if (unused > 0)
      result.warnings.push_back(name + ": " + std::to_string(unused) + " vertices are used by no face (ignored)");
  }
  if (is_stl || options.weld_tolerance > 0.0) {
    const WeldResult weld = weld_vertices(mesh, options.weld_tolerance);
    if (!is_stl && weld.merged() > 0)
      result.warnings.push_back(name + ": welded " + std::to_string(weld.merged()) + " vertices closer than " +
                                format_mm(options.weld_tolerance) + " mm");
  }

  const int faces_read = mesh.num_faces();
  const DegenerateResult degenerate = drop_degenerate_faces(mesh);
  if (mesh.faces.empty())
    throw InputError(name + ": all " + std::to_string(faces_read) +
                     " faces have zero area (coincident or collinear corners); nothing is left — re-export the mesh");
  if (degenerate.dropped() > 0)
    result.warnings.push_back(name + ": dropped " + std::to_string(degenerate.dropped()) + " zero-area faces (" +
                              std::to_string(degenerate.repeated_index_faces) + " with a repeated corner, " +
                              std::to_string(degenerate.zero_area_faces) + " with collinear corners)");

  const NonManifoldCounts nm = count_non_manifold(mesh);
  if (!nm.manifold()) {
    const std::string what = std::to_string(nm.duplicate_faces) + " duplicate faces, " +
                             std::to_string(nm.non_manifold_edges) + " edges used by more than two faces, " +
                             std::to_string(nm.non_manifold_vertices) + " vertices joining separate fans";
    if (!options.repair_non_manifold)
      throw InputError(name + ": the mesh is not manifold (" + what +
                       "); repair it in a mesh editor or read it with non-manifold repair enabled");
    const int faces_before = mesh.num_faces();
    const NonManifoldRepair repair = repair_non_manifold(mesh);
    // Dropping more than a tenth of the surface is no longer a repair: the file is not one surface.
    if (repair.edge_faces_dropped > std::max(10, faces_before / 10))
      throw InputError(name + ": " + std::to_string(repair.edge_faces_dropped) + " of " + std::to_string(faces_before) +
                       " faces lie on edges shared by more than two faces; this is not one surface and cannot be "
                       "repaired safely — fix it in a mesh editor");
    result.warnings.push_back(name + ": the mesh was not manifold (" + what + "); repaired: dropped " +
                              std::to_string(repair.duplicate_faces_dropped) + " duplicate faces and " +
                              std::to_string(repair.edge_faces_dropped) + " extra faces on non-manifold edges, split " +
                              std::to_string(repair.vertices_split) + " vertices (adding " +
                              std::to_string(repair.vertices_added) + " copies)");
  }

  const std::vector<int> components = component_face_counts(mesh);
  if (components.size() > 1) {
    if (options.keep_largest_component) {
      const ComponentResult kept = keep_largest_component(mesh);
      result.warnings.push_back(name + ": " + std::to_string(components.size()) + " separate components (faces: " +
                                list_counts(components) + "); kept the largest (" + std::to_string(mesh.num_faces()) +
                                " faces), dropped " + std::to_string(kept.faces_dropped) + " faces");
    } else {
      result.warnings.push_back(name + ": " + std::to_string(components.size()) +
                                " separate components (faces: " + list_counts(components) + "); all kept");
    }
  }

  if (options.fix_orientation) {
    const OrientResult orient = orient_consistently(mesh);
    if (orient.faces_flipped > 0)
      result.warnings.push_back(name + ": inconsistent orientation: flipped " + std::to_string(orient.faces_flipped) +
                                " faces to agree with their neighbours");
    if (orient.non_orientable_components > 0)
      result.warnings.push_back(
          name + ": " + std::to_string(orient.non_orientable_components) +
          " component(s) cannot be oriented consistently (Möbius-like); orientation left as read");
    if (orient.closed_components_flipped > 0)
      result.warnings.push_back(name +
                                ": the closed mesh faced inward (negative volume); flipped all its faces outward");
    if (orient.open_components_flipped > 0)
      result.warnings.push_back(name +
                                ": the open mesh faced inward (negative volume when closed over its "
                                "boundary); flipped all its faces outward");
  }

  drop_unused_vertices(mesh);
  check_units(mesh, name, result.warnings);
  result.mesh = std::move(mesh);
  return result;
}

// ---- writing ---------------------------------------------------------------------------------------------

void check_writable(const TriMesh& mesh, const std::string& path) {
  const int nv = mesh.num_vertices();
  for (int fi = 0; fi < mesh.num_faces(); ++fi)
    for (int c : mesh.faces[fi])
      if (c < 0 || c >= nv)
        throw InputError("cannot write " + path + ": face " + std::to_string(fi) + " refers to vertex " +
                         std::to_string(c) + " but the mesh has " + std::to_string(nv) + " vertices");
  for (int v = 0; v < nv; ++v)
    if (!mesh.vertices[v].allFinite())
      throw InputError("cannot write " + path + ": vertex " + std::to_string(v) + " is not finite");
}

void put_u16(std::string& out, std::uint16_t x) {
  out.push_back(static_cast<char>(x & 0xff));
  out.push_back(static_cast<char>(x >> 8));
}
void put_u32(std::string& out, std::uint32_t x) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((x >> (8 * k)) & 0xff));
}
void put_u64(std::string& out, std::uint64_t x) {
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((x >> (8 * k)) & 0xff));
}
void put_f32(std::string& out, double x) {
  put_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(x)));
}
void put_f64(std::string& out, double x) {
  put_u64(out, std::bit_cast<std::uint64_t>(x));
}

}  // namespace

ReadResult read_mesh_from_memory(std::string_view data, const std::string& name, const ReadOptions& options) {
  const std::string ext = lower_extension(name);
  if (ext != ".stl" && ext != ".ply" && ext != ".obj")
    throw InputError(name + ": unknown extension '" + ext + "'; CrownLink reads .stl, .ply and .obj meshes");
  if (data.empty()) throw InputError(name + ": the file is empty (0 bytes); re-export the mesh");
  if (!(options.weld_tolerance >= 0.0) || !std::isfinite(options.weld_tolerance))
    throw InputError(name + ": weld tolerance must be a finite number of mm >= 0, not " +
                     std::to_string(options.weld_tolerance));
  if (ext == ".stl") return clean(mesh_parsers::parse_stl(data, name), name, options);
  if (ext == ".ply") return clean(mesh_parsers::parse_ply(data, name), name, options);
  return clean(mesh_parsers::parse_obj(data, name), name, options);
}

ReadResult read_mesh(const std::string& path, const ReadOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    throw InputError(path + ": cannot look at the file (" + ec.message() +
                     "); check the permissions of the folders on its path");  // e.g. a folder it may not enter
  if (!fs::exists(status))
    throw InputError(path + ": no such file; check the path (relative paths start at the current folder)");
  if (fs::is_directory(status))
    throw InputError(path + ": is a folder, not a mesh file; give a .stl, .ply or .obj file");
  const std::string ext = lower_extension(path);
  if (ext != ".stl" && ext != ".ply" && ext != ".obj")
    throw InputError(path + ": unknown extension '" + ext + "'; CrownLink reads .stl, .ply and .obj meshes");
  if (!fs::is_regular_file(status)) throw InputError(path + ": not a regular file; give a .stl, .ply or .obj file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read its size (" + ec.message() + "); check the file's permissions");
  if (size > options.max_file_bytes)
    throw InputError(path + ": the file is " + std::to_string(size >> 20) + " MiB, larger than the " +
                     std::to_string(options.max_file_bytes >> 20) +
                     " MiB limit; a tooth mesh is far smaller — "
                     "decimate it first");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + "); check the file's permissions");
  std::string data(static_cast<size_t>(size), '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  if (in.bad() || static_cast<std::uintmax_t>(in.gcount()) != size)
    throw InputError(path + ": read error after " + std::to_string(in.gcount()) + " of " + std::to_string(size) +
                     " bytes; check the disk or copy the file again");
  return read_mesh_from_memory(data, path, options);
}

void write_stl(const TriMesh& mesh, const std::string& path) {
  check_writable(mesh, path);
  std::string out;
  out.reserve(84 + 50 * mesh.faces.size());
  std::string header = "CrownLink binary STL, units: mm";
  header.resize(80, ' ');
  out += header;
  put_u32(out, static_cast<std::uint32_t>(mesh.faces.size()));
  for (const Triangle& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    n = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
    for (int k = 0; k < 3; ++k) put_f32(out, n[k]);
    for (const Vec3* p : {&a, &b, &c})
      for (int k = 0; k < 3; ++k) put_f32(out, (*p)[k]);
    put_u16(out, 0);
  }
  write_file_atomically(path, out);
}

void write_ply(const TriMesh& mesh, const std::string& path) {
  check_writable(mesh, path);
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment CrownLink, units: mm\n"
         << "element vertex " << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n"
         << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = header.str();
  out.reserve(out.size() + 24 * mesh.vertices.size() + 13 * mesh.faces.size());
  for (const Vec3& p : mesh.vertices)
    for (int k = 0; k < 3; ++k) put_f64(out, p[k]);
  for (const Triangle& f : mesh.faces) {
    out.push_back(3);
    for (int c : f) put_u32(out, static_cast<std::uint32_t>(c));
  }
  write_file_atomically(path, out);
}

void write_mesh(const TriMesh& mesh, const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".stl") return write_stl(mesh, path);
  if (ext == ".ply") return write_ply(mesh, path);
  throw InputError("cannot write " + path + ": unknown extension '" + ext + "'; CrownLink writes .stl and .ply");
}

}  // namespace crownlink
