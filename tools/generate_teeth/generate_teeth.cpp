// crownlink-generate-teeth: builds the bundled standard tooth library (assets/teeth) from analytic crown
// shapes, checks what it wrote by reading it back, and optionally renders previews.
//
//   crownlink-generate-teeth OUTDIR [--preview PNGDIR] [--only incisor|molar]
//   crownlink-generate-teeth --render MESH PNG      (preview of any mesh file, e.g. for comparison)
#include <crownlink/core/exceptions.h>
#include <crownlink/frame/frame_report.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "crown_mesher.h"
#include "mesh_checks.h"
#include "preview.h"
#include "tooth_shape.h"

namespace crownlink::toothgen {
namespace {

double g_vertex_scale = 1.0;  // --draft F: fewer vertices for quick looks while tuning shapes

struct SeedPoints {
  std::array<Vec3, 4> points;  // A, B, C, D: mesh vertices nearest the probed surface points
};

SeedPoints find_landmarks(const ToothSpec& spec, const TriMesh& mesh) {
  const CrownSurface surface(*spec.shape);
  SeedPoints out;
  for (int i = 0; i < 4; ++i) {
    const LandmarkProbe& probe = spec.landmark_probes[i];
    const Vec3 on_surface = surface.hit(probe.origin, probe.direction.normalized(), 4.0);
    double best = 1e300;
    for (const Vec3& v : mesh.vertices) {
      const double d = (v - on_surface).squaredNorm();
      if (d < best) {
        best = d;
        out.points[i] = v;
      }
    }
  }
  return out;
}

std::string json_vec(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.4f, %.4f, %.4f]", v.x(), v.y(), v.z());
  return buf;
}

void write_sidecar(const ToothSpec& spec, const SeedPoints& lm, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw IoError("cannot write " + path);
  std::fprintf(f,
               "{\n  \"fdi\": %d,\n  \"name\": \"%s\",\n  \"units\": \"mm\",\n  \"file\": \"%s.stl\",\n"
               "  \"axes\": {\"occlusal\": [0, 0, 1], \"buccal\": [1, 0, 0], \"mesial\": [0, 1, 0]},\n"
               "  \"landmarks\": {\n    \"A\": %s,\n    \"B\": %s,\n    \"C\": %s,\n    \"D\": %s\n  }\n}\n",
               spec.fdi, spec.name.c_str(), spec.file_stem.c_str(), json_vec(lm.points[0]).c_str(),
               json_vec(lm.points[1]).c_str(), json_vec(lm.points[2]).c_str(), json_vec(lm.points[3]).c_str());
  if (std::fclose(f) != 0) throw IoError("cannot write " + path);
}

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)) * 180.0 / std::numbers::pi;
}

/// Builds, writes and verifies one tooth; returns false when a check fails.
bool generate(const ToothSpec& spec, const std::filesystem::path& out_dir, const std::string& preview_dir) {
  const auto start = std::chrono::steady_clock::now();
  MesherOptions options;
  options.target_vertices = static_cast<int>(spec.target_vertices * g_vertex_scale);
  MesherReport report;
  const TriMesh mesh = mesh_crown(*spec.shape, options, &report);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s (FDI %d): %d rings, target edge %.3f mm, %d Delaunay flips, %d unfold rounds, %.1f s\n",
              spec.name.c_str(), spec.fdi, report.rings, report.target_edge, report.flips, report.unfold_iterations,
              seconds);
  const MeshFacts facts = measure(mesh, spec.shape->star_centre());
  std::printf("%s", describe(facts).c_str());
  double worst = 0.0;
  int worst_v = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const double d = std::abs(spec.shape->field(mesh.vertices[v]));
    if (d > worst) {
      worst = d;
      worst_v = v;
    }
  }
  std::printf("  vertices on the analytic surface: max |field| %.2e mm (vertex %d at %s)\n", worst, worst_v,
              json_vec(mesh.vertices[worst_v]).c_str());
  // Orientation against the analytic outward direction: every face normal must agree with the mean
  // surface normal (field gradient) at its corners.
  const CrownSurface surface(*spec.shape);
  int against_field = 0;
  for (const Triangle& f : mesh.faces)
    if (is_folded(surface, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]])) ++against_field;
  std::printf("  faces against the analytic outward normal: %d\n", against_field);

  const std::string stl = (out_dir / (spec.file_stem + ".stl")).string();
  write_stl(mesh, stl);

  // Read back what was written, as every user of the file will.
  const ReadResult back = read_mesh(stl);
  const MeshTopology topology(back.mesh);
  const bool counts_ok = back.mesh.num_vertices() == mesh.num_vertices() && back.mesh.num_faces() == mesh.num_faces();
  std::printf("  read back %s (%s, %ju bytes): %d vertices, %d triangles, %zu boundary loop(s), %zu warning(s)\n",
              stl.c_str(), back.format.c_str(), static_cast<std::uintmax_t>(std::filesystem::file_size(stl)),
              back.mesh.num_vertices(), back.mesh.num_faces(), topology.boundary_loops().size(), back.warnings.size());
  for (const std::string& w : back.warnings) std::printf("    warning: %s\n", w.c_str());

  // Landmark seeds: the analytic landmark points snapped to the nearest vertex. Then the application's
  // frame step on them (SEF picks within 2 mm, frame), to report what it will make of them.
  const SeedPoints lm = find_landmarks(spec, back.mesh);
  Landmarks seeds;
  for (int i = 0; i < 4; ++i) seeds[i] = lm.points[i];
  const FrameReport frame = run_frame_step(back.mesh, topology, seeds);
  for (int i = 0; i < 4; ++i)
    std::printf("  landmark %s %s, SEF pick %s (%.2f mm away)\n", Landmarks::name(i), json_vec(seeds[i]).c_str(),
                json_vec(frame.picks[i].point).c_str(), (frame.picks[i].point - seeds[i]).norm());
  write_sidecar(spec, lm, (out_dir / (spec.file_stem + ".json")).string());
  const Vec3 ab = lm.points[1] - lm.points[0], cd = lm.points[3] - lm.points[2];
  std::printf("  A-B is %.1f deg off X, C-D %.1f deg off Y\n", angle_deg(ab, Vec3::UnitX()),
              angle_deg(cd, Vec3::UnitY()));
  const double z_tilt =
      std::acos(std::clamp(frame.frame.frame.z.dot(Vec3::UnitZ()), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  std::printf("  frame from the seeds after SEF: Z %s (%.1f deg off +Z), X %s\n", json_vec(frame.frame.frame.z).c_str(),
              z_tilt, json_vec(frame.frame.frame.x).c_str());

  const bool ok = counts_ok && back.warnings.empty() && topology.boundary_loops().size() == 1 &&
                  facts.components == 1 && facts.euler == 1 && facts.non_manifold_edges == 0 &&
                  facts.inconsistent_edges == 0 && against_field == 0 && facts.enclosed_volume > 0.0;
  std::printf("  checks: %s\n", ok ? "all passed" : "FAILED");

  if (!preview_dir.empty()) {
    const std::string png = (std::filesystem::path(preview_dir) / ("teeth-" + spec.file_stem + ".png")).string();
    char title[256];
    std::snprintf(title, sizeof title, "%s (FDI %d)  %d vertices", spec.name.c_str(), spec.fdi, mesh.num_vertices());
    render_preview(mesh, standard_views(), 260, title, png);
    std::printf("  preview %s\n", png.c_str());
  }
  return ok;
}

/// Puts an open crown of unknown pose into a comparable pose: the margin loop's centroid at the origin,
/// its plane normal (toward the crown's bulk) along +Z, then a turn by `azimuth` about Z.
void orient_open_crown(TriMesh& mesh, double azimuth) {
  const MeshTopology topology(mesh);
  if (topology.boundary_loops().empty()) return;
  const auto& loop = topology.boundary_loops().front();
  Vec3 centre = Vec3::Zero();
  for (int v : loop) centre += mesh.vertices[v];
  centre /= static_cast<double>(loop.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int v : loop) cov += (mesh.vertices[v] - centre) * (mesh.vertices[v] - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Vec3 z = eig.eigenvectors().col(0);
  Vec3 bulk = Vec3::Zero();
  for (const Vec3& p : mesh.vertices) bulk += p;
  bulk /= static_cast<double>(mesh.num_vertices());
  if (z.dot(bulk - centre) < 0.0) z = -z;
  const Vec3 x0 = eig.eigenvectors().col(2);
  const Vec3 y0 = z.cross(x0);
  const Vec3 x = std::cos(azimuth) * x0 + std::sin(azimuth) * y0, y = z.cross(x);
  for (Vec3& p : mesh.vertices) {
    const Vec3 d = p - centre;
    p = Vec3(d.dot(x), d.dot(y), d.dot(z));
  }
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if ((args.size() == 3 || args.size() == 4) && args[0] == "--render") {
    ReadResult r = read_mesh(args[1]);
    if (args.size() == 4) orient_open_crown(r.mesh, std::stod(args[3]) * std::numbers::pi / 180.0);
    render_preview(r.mesh, standard_views(), 260, std::filesystem::path(args[1]).filename().string(), args[2]);
    return 0;
  }
  std::string out_dir, preview_dir, only;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--preview" && i + 1 < args.size()) {
      preview_dir = args[++i];
    } else if (args[i] == "--draft" && i + 1 < args.size()) {
      g_vertex_scale = std::stod(args[++i]);
    } else if (args[i] == "--only" && i + 1 < args.size()) {
      only = args[++i];
    } else if (out_dir.empty() && args[i].rfind("--", 0) != 0) {
      out_dir = args[i];
    } else {
      out_dir.clear();
      break;
    }
  }
  if (out_dir.empty()) {
    std::fprintf(stderr,
                 "usage: crownlink-generate-teeth OUTDIR [--preview PNGDIR] [--only incisor|molar]\n"
                 "       crownlink-generate-teeth --render MESH PNG\n");
    return 2;
  }
  std::filesystem::create_directories(out_dir);
  if (!preview_dir.empty()) std::filesystem::create_directories(preview_dir);
  bool ok = true;
  if (only.empty() || only == "incisor") ok = generate(make_incisor_11(), out_dir, preview_dir) && ok;
  if (only.empty() || only == "molar") ok = generate(make_molar_16(), out_dir, preview_dir) && ok;
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace crownlink::toothgen

int main(int argc, char** argv) {
  try {
    return crownlink::toothgen::run(argc, argv);
  } catch (const crownlink::InputError& e) {
    std::fprintf(stderr, "crownlink-generate-teeth: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crownlink-generate-teeth: %s\n", e.what());
    return 1;
  }
}
