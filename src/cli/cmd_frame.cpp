// crownlink-cli frame FILE (--landmarks L.json | --auto [--refine]) [--json OUT.json] [--flip-z]
// [--criterion C] [--radius MM]: SEF picks, the tooth frame, its box and the occlusal/axial/margin counts; a summary on
// stdout, the frame JSON of DESIGN.md written atomically with --json.
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/frame/frame_report.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/plausibility.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "command_registry.h"
#include "output_paths.h"

namespace crownlink::cli {
namespace {

const char* kUsage =
    "frame FILE (--landmarks L.json | --auto [--refine]) [--json OUT.json] [--flip-z] "
    "[--criterion normal-peak|smoothed-gaussian|raw-gaussian] [--radius MM]";

std::string num(double x, const char* fmt = "%.3f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

std::string vec(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return buf;
}

[[noreturn]] void usage_error(const std::string& what) {
  throw InputError(what + " (usage: crownlink-cli " + kUsage + ")");
}

int run_frame(const std::vector<std::string>& args) {
  std::string file, landmarks_path, json_out;
  bool use_auto = false;
  FrameStepOptions options;
  AutoOptions auto_options;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const char* what) -> const std::string& {
      if (i + 1 >= args.size()) usage_error(a + " needs " + what);
      return args[++i];
    };
    if (a == "--landmarks") {
      landmarks_path = value("a landmarks file");
    } else if (a == "--auto") {
      use_auto = true;
    } else if (a == "--json") {
      json_out = value("an output file");
    } else if (a == "--refine") {
      auto_options.refine = true;  // SEF on the automatic seeds (off by default: it tilts the frame)
    } else if (a == "--no-refine") {
      auto_options.refine = false;  // the default; accepted for scripts written before it was
    } else if (a == "--flip-z") {
      options.frame.flip_z = true;
    } else if (a == "--criterion") {
      const std::string& c = value("a criterion");
      if (c == "normal-peak")
        options.sef.criterion = SefCriterion::NormalPeak;
      else if (c == "smoothed-gaussian")
        options.sef.criterion = SefCriterion::SmoothedGaussian;
      else if (c == "raw-gaussian")
        options.sef.criterion = SefCriterion::RawGaussian;
      else
        usage_error("unknown criterion '" + c + "'");
    } else if (a == "--radius") {
      const std::string& r = value("a radius in mm");
      std::size_t used = 0;
      double mm = 0;
      try {
        mm = std::stod(r, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != r.size() || !(mm > 0) || !std::isfinite(mm))
        usage_error("--radius must be a positive number of mm, got '" + r + "'");
      options.sef.radius = mm;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (file.empty()) {
      file = a;
    } else {
      usage_error("more than one FILE given ('" + file + "' and '" + a + "')");
    }
  }
  if (file.empty()) usage_error("no FILE given");
  if (use_auto == !landmarks_path.empty()) usage_error("give exactly one of --landmarks L.json and --auto");

  // Read the inputs before any work, so that a bad landmarks file fails fast.
  std::optional<Landmarks> seeds;
  std::string seed_source;
  if (!landmarks_path.empty()) {
    seeds = read_landmarks(landmarks_path);
    seed_source = landmarks_path;
  } else if (auto side = read_sidecar_landmarks(file)) {
    seeds = side;
    seed_source = sidecar_path(file) + " (sidecar seeds)";
  }
  if (!json_out.empty()) check_output_file(json_out, "--json", "frame.json", "output path");
  const ReadResult read = read_mesh(file);
  PlausibilityOptions size_only;  // a frame needs no margin (closed meshes have one too); the size must be a tooth's
  size_only.require_margin = false;
  size_only.require_one_loop = false;
  require_plausible_tooth(read.mesh, file, size_only);
  const MeshTopology topology(read.mesh);
  FrameReport report = seeds ? run_frame_step(read.mesh, topology, *seeds, options)
                             : run_frame_step_auto(read.mesh, topology, auto_options, options);
  if (seeds && use_auto)
    report.notes.insert(report.notes.begin(), "--auto used the sidecar's seeds " + sidecar_path(file));
  for (const std::string& w : read.warnings) report.notes.push_back("reading: " + w);

  if (!json_out.empty()) {
    json::Value v = frame_to_json(report);
    json::Value root = json::Value::object();
    root["input"] = file;
    root["seeds_from"] = seeds ? seed_source : std::string("automatic");
    for (const auto& [k, member] : v.as_object()) root[k] = member;
    make_parent_folder(json_out);
    write_file_atomically(json_out, json::dump(root) + "\n");
  }

  std::ostream& out = std::cout;
  out << "file:       " << file << " (" << read.mesh.num_vertices() << " vertices, " << read.mesh.num_faces()
      << " triangles)\n"
      << "seeds:      " << (seeds ? seed_source : std::string("automatic")) << "\n";
  for (int i = 0; i < 4; ++i) {
    const SefResult& p = report.picks[i];
    out << "  " << Landmarks::name(i) << ": vertex " << p.vertex << " at " << vec(p.point)
        << ", K = " << num(p.gaussian_curvature, "%.4g") << " /mm^2 (" << p.reason << ")\n";
  }
  const LocalFrame& f = report.frame.frame;
  const LocalBox& b = report.frame.box;
  out << "origin O:   " << vec(f.origin) << "\n"
      << "X (AB):     " << vec(f.x) << "\n"
      << "Y (Z x X):  " << vec(f.y) << "\n"
      << "Z:          " << vec(f.z) << (report.frame.z_flipped ? " (reversed AB x CD)" : "") << "\n"
      << "box:        " << vec(b.min) << " .. " << vec(b.max) << " mm in (X, Y, Z)\n"
      << "regions:    " << report.counts.occlusal << " occlusal, " << report.counts.axial << " axial, "
      << report.counts.margin << " in the margin band\n";
  for (const std::string& n : report.notes) out << "note:       " << n << "\n";
  if (!json_out.empty()) out << "wrote:      " << json_out << "\n";
  return kOk;
}

const RegisterCommand kRegister{
    {"frame", kUsage, "SEF landmarks, the tooth's local frame, its box and occlusal/axial classes", run_frame}};

}  // namespace
}  // namespace crownlink::cli
