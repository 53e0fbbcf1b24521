// crownlink-cli design FILE (--landmarks L.json | --auto) [--edits E.json] [--params P.json] --out DIR
//                      [--report R.json] [--session S.json]
// The whole pipeline headless: frame, initial abutment, the edits with the abutment following (L-FFD),
// the four STL exports and report.json. Every input is read and checked before anything is written.
#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/design/design_report.h>
#include <crownlink/design/design_session.h>
#include <crownlink/frame/landmarks.h>

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "command_registry.h"
#include "output_paths.h"

namespace crownlink::cli {
namespace {

void add(StageTimings& sum, const StageTimings& t) {
  sum.dmffd_crown_ms += t.dmffd_crown_ms;
  sum.dmffd_abutment_ms += t.dmffd_abutment_ms;
  sum.thickness_ms += t.thickness_ms;
  sum.smoothing_ms += t.smoothing_ms;
  sum.total_ms += t.total_ms;
  sum.erosion += t.erosion;
  sum.iterations += t.iterations;
}

/// design's command line.
struct DesignArgs {
  std::string file, landmarks_path, edits_path, params_path, out_dir, report_path, session_path;
  bool use_auto = false;
};

DesignArgs parse_design_args(const std::vector<std::string>& args) {
  DesignArgs d;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= args.size()) throw InputError(std::string(name) + " needs a value");
      return args[++i];
    };
    if (a == "--landmarks")
      d.landmarks_path = value("--landmarks");
    else if (a == "--auto")
      d.use_auto = true;
    else if (a == "--edits")
      d.edits_path = value("--edits");
    else if (a == "--params")
      d.params_path = value("--params");
    else if (a == "--out")
      d.out_dir = value("--out");
    else if (a == "--report")
      d.report_path = value("--report");
    else if (a == "--session")
      d.session_path = value("--session");
    else if (!a.empty() && a[0] == '-')
      throw InputError("unknown option " + a);
    else if (d.file.empty())
      d.file = a;
    else
      throw InputError("more than one FILE given (" + d.file + ", " + a + ")");
  }
  if (d.file.empty())
    throw InputError(
        "no FILE given (usage: crownlink-cli design FILE (--landmarks L.json | --auto) "
        "[--edits E.json] [--params P.json] --out DIR [--report R.json] [--session S.json])");
  if (d.use_auto == !d.landmarks_path.empty()) throw InputError("give exactly one of --landmarks L.json or --auto");
  if (d.out_dir.empty()) throw InputError("--out DIR is required (the four STL files and report.json go there)");
  return d;
}

/// The design's summary on standard output: the thickness per region, the crossings, the undercuts, the
/// warnings and the files written.
void print_summary(const std::string& file, size_t num_edits, int iterations, const ThicknessReport& rep,
                   json::Value& r, const std::vector<std::string>& warnings, const ExportPaths& out,
                   const std::string& report_file, const std::string& session_path) {
  std::cout << "design " << file << ": " << num_edits << (num_edits == 1 ? " edit, " : " edits, ") << iterations
            << (iterations == 1 ? " loop iteration\n" : " loop iterations\n") << "  axial    min " << rep.axial.min
            << " max " << rep.axial.max << " in range " << 100.0 * rep.axial.in_range_fraction << "%\n"
            << "  occlusal min " << rep.occlusal.min << " max " << rep.occlusal.max << " in range "
            << 100.0 * rep.occlusal.in_range_fraction << "%\n"
            << "  margin band " << rep.margin_excluded << " vertices reported apart\n"
            << "  all in range: " << (rep.all_in_range ? "yes" : "NO") << "\n";
  for (const char* part : {"abutment", "crown_solid"}) {
    json::Value& c = r["self_intersections"][part];
    const int pairs = c["crossing_face_pairs"].as_int(), folds = c["folded_edges"].as_int();
    std::cout << "  " << part << ": "
              << (pairs + folds == 0
                      ? std::string("does not cross itself")
                      : std::to_string(pairs) + " crossing face pairs, " + std::to_string(folds) + " folded edges")
              << "\n";
  }
  if (const json::Value* u = r.find("undercuts")) {
    const json::Value& best = u->at("least_undercut_axis");
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "  undercuts: " << u->at("undercut_area").as_number() << " of "
         << u->at("area").as_number() << " mm2 of the abutment face away from the frame's z, deepest "
         << std::setprecision(2) << u->at("max_depth").as_number() << " mm; least along an axis "
         << std::setprecision(0) << best.at("tilt_deg").as_number() << " deg from z: " << std::setprecision(1)
         << best.at("undercut_area").as_number() << " mm2\n";
    std::cout << line.str();
  }
  for (const auto& s : warnings) std::cout << "  warning: " << s << "\n";
  std::cout << "  wrote " << out.crown << ", " << out.abutment << ", " << out.inner_crown << ", " << out.crown_solid
            << ", " << report_file << (session_path.empty() ? "" : ", " + session_path) << "\n";
}

int run_design(const std::vector<std::string>& args) {
  const DesignArgs in = parse_design_args(args);

  // Read and check every input before any work or any write.
  std::optional<Landmarks> landmarks;
  if (!in.landmarks_path.empty()) landmarks = read_landmarks(in.landmarks_path);
  const std::vector<Edit> edits = in.edits_path.empty() ? std::vector<Edit>{} : read_edits_file(in.edits_path);
  const DesignParams params = in.params_path.empty() ? DesignParams{} : read_params_file(in.params_path);
  check_output_folder(in.out_dir, "--out " + in.out_dir, "output folder");
  if (!in.report_path.empty()) check_output_file(in.report_path, "--report", "report.json", "report path");
  if (!in.session_path.empty())
    check_output_file(in.session_path, "--session", "design.crownlink.json", "session path");

  const auto t0 = std::chrono::steady_clock::now();
  DesignSession session;
  session.load_tooth(in.file);
  session.set_params(params);
  if (landmarks) {
    for (int i = 0; i < 4; ++i) session.set_landmark(static_cast<char>('A' + i), (*landmarks)[i]);
  } else {
    session.auto_landmarks();
  }
  std::vector<std::string> warnings = session.all_warnings();
  session.generate_abutment();
  StageTimings total;
  add(total, session.last_timings());
  json::Value edit_log = json::Value::array();
  for (const Edit& e : edits) {
    session.apply_edit(e);
    add(total, session.last_timings());
    json::Value o = json::Value::object();
    o["edit"] = e.describe();
    o["iterations"] = session.last_timings().iterations;
    o["timings_ms"] = timings_to_json(session.last_timings());
    json::Value w = json::Value::array();
    for (const auto& s : session.warnings()) w.push_back(s);
    o["warnings"] = std::move(w);
    edit_log.push_back(std::move(o));
  }
  warnings = session.all_warnings();

  const ExportPaths out = session.export_all(in.out_dir);
  const ThicknessReport rep = session.thickness_report();

  json::Value r = design_report(session, out);
  r["input"] = in.file;
  r["iterations"] = total.iterations;  // over generation and every edit (the session keeps the last)
  r["timings_ms"] = timings_to_json(total);
  r["edits"] = std::move(edit_log);
  r["wall_time_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::string report_file =
      in.report_path.empty() ? (std::filesystem::path(in.out_dir) / "report.json").string() : in.report_path;
  make_parent_folder(report_file);
  write_file_atomically(report_file, json::dump(r, 2) + "\n");
  if (!in.session_path.empty()) {  // the whole design, to go on with by hand: crownlink --session
    make_parent_folder(in.session_path);
    session.save(in.session_path);
  }

  print_summary(in.file, edits.size(), total.iterations, rep, r, warnings, out, report_file, in.session_path);
  return rep.all_in_range ? kOk : kOutOfRange;
}

const RegisterCommand reg{
    {"design",
     "design FILE (--landmarks L.json | --auto) [--edits E.json] [--params P.json] --out DIR [--report R.json]\n"
     "         [--session S.json]",
     "designs crown and abutment (L-FFD) and writes the four STL files and report.json (and the session, to\n"
     "      open in crownlink with --session)",
     run_design}};

}  // namespace
}  // namespace crownlink::cli
