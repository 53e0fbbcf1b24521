#include "report.h"

#include <crownlink/core/atomic_file.h>

namespace crownlink::app {

json::Value build_report(const DesignSession& s, const ExportPaths& outputs) {
  json::Value r = json::Value::object();
  r["input"] = s.tooth_name();
  r["vertices"] = s.crown().num_vertices();
  r["triangles"] = s.crown().num_faces();
  json::Value lms = json::Value::object();
  for (int i = 0; i < 4; ++i) {
    const char id = static_cast<char>('A' + i);
    if (const auto lm = s.landmark(id)) {
      json::Value l = json::Value::object();
      l["seed"] = json::Value(lm->seed);
      l["vertex"] = lm->vertex;
      l["point"] = json::Value(lm->point);
      l["gaussian_curvature"] = lm->gaussian_curvature;
      lms[std::string(1, id)] = l;
    }
  }
  r["landmarks"] = lms;
  if (s.has_frame()) {
    const LocalFrame& f = s.frame();
    json::Value fr = json::Value::object();
    fr["origin"] = json::Value(f.origin);
    fr["x"] = json::Value(f.x);
    fr["y"] = json::Value(f.y);
    fr["z"] = json::Value(f.z);
    fr["bbox_min"] = json::Value(s.box().min);
    fr["bbox_max"] = json::Value(s.box().max);
    r["frame"] = fr;
    int occ = 0, ax = 0, margin = 0;
    const RegionLabels& lab = s.labels();
    for (std::size_t i = 0; i < lab.region.size(); ++i) {
      (lab.region[i] == Region::Occlusal ? occ : ax) += 1;
      if (i < lab.in_margin_band.size() && lab.in_margin_band[i] != 0) ++margin;
    }
    json::Value reg = json::Value::object();
    reg["occlusal"] = occ;
    reg["axial"] = ax;
    reg["margin"] = margin;
    r["regions"] = reg;
  }
  r["params"] = params_to_json(s.params());
  if (s.has_abutment()) {
    const ThicknessReport t = s.thickness_report();
    json::Value th = json::Value::object();
    th["method"] = to_string(t.method);
    th["measures"] = "crown outer surface to abutment surface; the ceramic is thinner by the cement gap";
    th["margin_excluded"] = t.margin_excluded;
    th["axial"] = stats_to_json(t.axial);
    th["occlusal"] = stats_to_json(t.occlusal);
    th["margin"] = stats_to_json(t.margin);
    th["forced_too_thick"] = forced_to_json(s.forced_too_thick());
    r["thickness"] = th;
    r["all_in_range"] = t.all_in_range;
    const StageTimings& tm = s.last_timings();
    r["iterations"] = tm.iterations;
    json::Value ms = json::Value::object();
    ms["dmffd_crown"] = tm.dmffd_crown_ms;
    ms["dmffd_abutment"] = tm.dmffd_abutment_ms;
    ms["thickness"] = tm.thickness_ms;
    ms["smoothing"] = tm.smoothing_ms;
    ms["total"] = tm.total_ms;
    r["timings_ms"] = ms;
  }
  json::Value w = json::Value::array();
  for (const auto& line : s.all_warnings()) w.push_back(line);
  r["warnings"] = w;
  json::Value h = json::Value::array();
  for (const auto& line : s.history()) h.push_back(line);
  r["history"] = h;
  json::Value out = json::Value::object();
  out["crown"] = outputs.crown;
  out["abutment"] = outputs.abutment;
  out["inner_crown"] = outputs.inner_crown;
  out["crown_solid"] = outputs.crown_solid;
  r["outputs"] = out;
  r["generator"] = "crownlink (GUI)";
  return r;
}

void write_report(const DesignSession& session, const ExportPaths& outputs, const std::string& path) {
  write_file_atomically(path, json::dump(build_report(session, outputs)) + "\n");
}

}  // namespace crownlink::app
