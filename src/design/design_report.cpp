// report.json of a design. See design_report.h.
#include <crownlink/design/design_report.h>
#include <crownlink/design/solids.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/geometry/undercut.h>
#include <crownlink/mesh/self_intersection.h>

namespace crownlink {

json::Value timings_to_json(const StageTimings& t) {
  json::Value o = json::Value::object();
  o["dmffd_crown"] = t.dmffd_crown_ms;
  o["dmffd_abutment"] = t.dmffd_abutment_ms;
  o["thickness"] = t.thickness_ms;
  o["smoothing"] = t.smoothing_ms;
  o["total"] = t.total_ms;
  // Our loop's part of dmffd_abutment by stage (all 0 with the paper's loop).
  json::Value e = json::Value::object();
  e["setup"] = t.erosion.setup_ms;
  e["placement"] = t.erosion.placement_ms;
  e["crossing_repair"] = t.erosion.crossing_repair_ms;
  e["relaxation"] = t.erosion.relaxation_ms;
  e["corrections"] = t.erosion.corrections_ms;
  o["erosion_stages"] = std::move(e);
  return o;
}

json::Value undercuts_to_json(const TriMesh& abutment, const Vec3& axis) {
  const Undercuts u = find_undercuts(abutment, axis);
  json::Value o = json::Value::object();
  o["measured"] = "open abutment surface; the crown seated along -axis";
  o["axis"] = json::Value(u.axis);
  o["area"] = u.area;
  o["undercut_area"] = u.undercut_area;
  o["max_depth"] = u.max_depth;
  if (u.deepest_vertex >= 0) o["deepest_point"] = json::Value(abutment.vertices[u.deepest_vertex]);
  json::Value deeper = json::Value::object();
  for (const double limit : {0.0, 0.1, 0.25, 0.5}) {
    int n = 0;
    for (const double d : u.depth) n += d > limit ? 1 : 0;
    deeper[limit == 0.0 ? "0" : limit == 0.1 ? "0.1" : limit == 0.25 ? "0.25" : "0.5"] = n;
  }
  o["vertices_deeper_than"] = std::move(deeper);
  const InsertionSearchOptions search;
  const InsertionAxis best = least_undercut_axis(abutment, axis, search);
  json::Value b = json::Value::object();
  b["axis"] = json::Value(best.axis);
  b["tilt_deg"] = best.tilt_deg;
  b["undercut_area"] = best.undercut_area;
  b["searched_within_deg"] = search.max_tilt_deg;
  o["least_undercut_axis"] = std::move(b);
  return o;
}

json::Value design_report(const DesignSession& s, const ExportPaths& outputs) {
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
      lms[std::string(1, id)] = std::move(l);
    }
  }
  r["landmarks"] = std::move(lms);
  if (s.has_frame()) {
    const LocalFrame& f = s.frame();
    json::Value fr = json::Value::object();
    fr["origin"] = json::Value(f.origin);
    fr["x"] = json::Value(f.x);
    fr["y"] = json::Value(f.y);
    fr["z"] = json::Value(f.z);
    fr["bbox_min"] = json::Value(s.box().min);
    fr["bbox_max"] = json::Value(s.box().max);
    r["frame"] = std::move(fr);
    const RegionCounts counts = count_regions(s.labels());
    json::Value reg = json::Value::object();
    reg["occlusal"] = counts.occlusal;
    reg["axial"] = counts.axial;
    reg["margin"] = counts.margin;
    if (s.params().transition_band > 0) reg["transition"] = counts.transition;
    r["regions"] = std::move(reg);
  }
  r["params"] = params_to_json(s.params());
  if (s.has_abutment()) {
    const ThicknessReport t = s.thickness_report();
    json::Value th = json::Value::object();
    th["method"] = to_string(t.method);
    th["measured"] = "crown vertex to abutment surface; the ceramic is thinner by the cement gap";
    th["margin_excluded"] = t.margin_excluded;
    th["axial"] = stats_to_json(t.axial);
    th["occlusal"] = stats_to_json(t.occlusal);
    th["margin"] = stats_to_json(t.margin);
    if (s.params().transition_band > 0) th["transition"] = stats_to_json(t.transition);
    th["forced_too_thick"] = forced_to_json(s.forced_too_thick());
    r["thickness"] = std::move(th);
    r["all_in_range"] = t.all_in_range;
    r["iterations"] = s.last_timings().iterations;
    r["timings_ms"] = timings_to_json(s.last_timings());
  }
  json::Value w = json::Value::array();
  for (const auto& line : s.all_warnings()) w.push_back(line);
  r["warnings"] = std::move(w);
  json::Value out = json::Value::object();
  out["crown"] = outputs.crown;
  out["abutment"] = outputs.abutment;
  out["inner_crown"] = outputs.inner_crown;
  out["crown_solid"] = outputs.crown_solid;
  r["outputs"] = std::move(out);
  if (s.has_abutment()) {
    const TriMesh abutment = s.closed_abutment(), solid = s.crown_solid();
    json::Value checks = json::Value::object();
    checks["abutment"] = check_watertight(abutment).describe();
    checks["crown_solid"] = check_watertight(solid).describe();
    r["watertight"] = std::move(checks);
    json::Value crossings = json::Value::object();
    const DesignSession::ExportCrossings found = s.export_crossings();  // from the searches that built them
    crossings["abutment"] = self_intersections_to_json(found.closed_abutment);
    crossings["inner_crown"] = self_intersections_to_json(found.inner_crown);
    crossings["crown_solid"] = self_intersections_to_json(found.crown_solid);
    r["self_intersections"] = std::move(crossings);
    r["undercuts"] = undercuts_to_json(s.abutment(), s.frame().z);
  }
  return r;
}

}  // namespace crownlink
