// crownlink-cli info FILE [--json]: reads a mesh (with the reader's cleaning) and prints its facts and
// the reader's warnings, human-readable or as JSON on stdout.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/self_intersection.h>

#include <cstdio>
#include <iostream>
#include <string>

#include "command_registry.h"

namespace crownlink::cli {
namespace {

std::string num(double x, const char* fmt = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

std::string vec(const Vec3& v) {
  char buf[128];  // one snprintf: GCC 12 warns (-Wrestrict, a false positive) on "(" + std::string
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return buf;
}

void print_human(const std::string& file, const ReadResult& read, const MeshFacts& f, const SelfIntersections& si,
                 std::ostream& out) {
  out << "file:         " << file << "\n"
      << "format:       " << read.format << "\n"
      << "vertices:     " << f.num_vertices << "\n"
      << "triangles:    " << f.num_faces << "\n"
      << "edges:        " << f.num_edges << " (Euler characteristic V-E+F = " << f.euler_characteristic << ")\n"
      << "components:   " << f.components << "\n";
  if (f.boundary_loops.empty() && f.boundary_edges == 0) {
    out << "boundary:     none (closed)\n";
  } else {
    out << "boundary:     " << f.boundary_loops.size() << (f.boundary_loops.size() == 1 ? " loop" : " loops") << ", "
        << f.boundary_edges << " boundary edges\n";
    for (size_t i = 0; i < f.boundary_loops.size(); ++i)
      out << "  loop " << i + 1 << ":     " << f.boundary_loops[i].vertex_count << " edges, "
          << num(f.boundary_loops[i].length, "%.2f") << " mm"
          << (i == 0 ? " (the cervical margin of an open crown)" : "") << "\n";
  }
  out << "manifold:     " << (f.manifold ? "yes" : "no") << " (edges: " << (f.edge_manifold ? "yes" : "no")
      << ", vertices: " << (f.vertex_manifold ? "yes" : "no");
  if (!f.manifold)
    out << "; " << f.non_manifold_edges << " non-manifold edges, " << f.non_manifold_vertices
        << " non-manifold vertices, " << f.duplicate_faces << " duplicate faces";
  out << ")\n"
      << "orientation:  " << (f.orientation_consistent ? "consistent" : "inconsistent") << "\n"
      << "closed:       " << (f.closed ? "yes" : "no") << "; watertight: " << (f.watertight ? "yes" : "no") << "\n"
      << "bbox min:     " << vec(f.bbox_min) << " mm\n"
      << "bbox max:     " << vec(f.bbox_max) << " mm\n"
      << "bbox size:    " << num(f.bbox_size.x(), "%.2f") << " x " << num(f.bbox_size.y(), "%.2f") << " x "
      << num(f.bbox_size.z(), "%.2f") << " mm (diagonal " << num(f.bbox_diagonal, "%.2f") << " mm)\n"
      << "area:         " << num(f.surface_area, "%.2f") << " mm^2\n"
      << "volume:       " << (f.has_volume ? num(f.volume, "%.2f") + " mm^3" : std::string("n/a (not watertight)"))
      << "\n"
      << "edge length:  mean " << num(f.mean_edge_length, "%.4f") << " mm, min " << num(f.shortest_edge_length, "%.4f")
      << " mm, max " << num(f.longest_edge_length, "%.4f") << " mm\n"
      << "crossings:    "
      << (si.none() ? std::string("none (the surface does not pass through itself)")
                    : std::to_string(si.pairs.size()) + " crossing face pairs, " + std::to_string(si.folded_edges) +
                          " folded edges, " + std::to_string(si.faces.size()) + " faces involved")
      << "\n";
  if (read.warnings.empty()) {
    out << "warnings:     none\n";
  } else {
    out << "warnings:     " << read.warnings.size() << "\n";
    for (const std::string& w : read.warnings) out << "  - " << w << "\n";
  }
}

int run_info(const std::vector<std::string>& args) {
  std::string file;
  bool as_json = false;
  for (const std::string& a : args) {
    if (a == "--json") {
      as_json = true;
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      throw InputError("unknown option '" + a + "' (usage: crownlink-cli info FILE [--json])");
    } else if (file.empty()) {
      file = a;
    } else {
      throw InputError("more than one FILE given ('" + file + "' and '" + a +
                       "'; usage: crownlink-cli info FILE [--json])");
    }
  }
  if (file.empty()) throw InputError("missing FILE (usage: crownlink-cli info FILE [--json])");

  const ReadResult read = read_mesh(file);
  const MeshFacts facts = compute_facts(read.mesh);
  const SelfIntersections crossings = find_self_intersections(read.mesh);
  if (as_json) {
    json::Value j = json::Value::object();
    j["file"] = file;
    j["format"] = read.format;
    j["facts"] = facts_to_json(facts);
    j["self_intersections"] = self_intersections_to_json(crossings);
    json::Value warnings = json::Value::array();
    for (const std::string& w : read.warnings) warnings.push_back(w);
    j["warnings"] = std::move(warnings);
    std::cout << json::dump(j, 2) << "\n";
  } else {
    print_human(file, read, facts, crossings, std::cout);
  }
  return std::cout.good() ? kOk : kFailure;
}

const RegisterCommand kRegisterInfo{{"info", "info FILE [--json]",
                                     "read a mesh (STL/PLY/OBJ) and print its facts and the reader's warnings",
                                     run_info}};

}  // namespace
}  // namespace crownlink::cli
