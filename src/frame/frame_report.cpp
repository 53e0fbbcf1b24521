#include <crownlink/frame/frame_report.h>

#include <cstdio>
#include <string>

namespace crownlink {

namespace {

void finish(const TriMesh& mesh, const MeshTopology& topology, const FrameStepOptions& options, FrameReport& r) {
  Landmarks points;
  for (int i = 0; i < 4; ++i) points[i] = r.picks[i].point;
  r.frame = build_frame(mesh, topology, points, options.frame);
  r.labels = classify_regions(mesh, topology, r.frame.frame, r.frame.box, options.classify);
  r.counts = count_regions(r.labels);
  r.notes.push_back("Z: " + r.frame.z_reason);
  if (!r.frame.origin_in_box)
    r.notes.emplace_back("the origin O lies outside the crown's box: line CD projects beyond the crown; check C and D");
  if (r.frame.ab_cd_angle_deg < 60.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "AB and CD meet at only %.0f degrees; buccolingual and mesiodistal picks "
                  "are usually near 90",
                  r.frame.ab_cd_angle_deg);
    r.notes.emplace_back(buf);
  }
}

}  // namespace

FrameReport run_frame_step(const TriMesh& mesh, const MeshTopology& topology, const Landmarks& seeds,
                           const FrameStepOptions& options) {
  FrameReport r;
  r.seeds = seeds;
  const GaussianCurvature curvature = gaussian_curvature(mesh, topology);
  for (int i = 0; i < 4; ++i) {
    SefOptions sef = options.sef;
    sef.label = std::string("the seed for ") + Landmarks::name(i);
    r.picks[i] = pick_feature(mesh, topology, curvature, seeds[i], sef);
  }
  finish(mesh, topology, options, r);
  return r;
}

FrameReport run_frame_step_auto(const TriMesh& mesh, const MeshTopology& topology, const AutoOptions& auto_options,
                                const FrameStepOptions& options) {
  AutoOptions a = auto_options;
  a.sef = options.sef;
  const AutoLandmarks al = auto_landmarks(mesh, topology, a);
  FrameReport r;
  r.seeds = al.seeds;
  r.picks = al.picks;
  r.notes = al.notes;
  finish(mesh, topology, options, r);
  return r;
}

json::Value frame_to_json(const FrameReport& r) {
  json::Value out = json::Value::object();
  json::Value& lm = out["landmarks"];
  lm = json::Value::object();
  for (int i = 0; i < 4; ++i) {
    json::Value l = json::Value::object();
    l["seed"] = json::Value(r.seeds[i]);
    l["vertex"] = r.picks[i].vertex;
    l["point"] = json::Value(r.picks[i].point);
    l["gaussian_curvature"] = r.picks[i].gaussian_curvature;
    l["criterion"] = to_string(r.picks[i].criterion);
    l["reason"] = r.picks[i].reason;
    lm[Landmarks::name(i)] = std::move(l);
  }
  json::Value& f = out["frame"];
  f = json::Value::object();
  f["origin"] = json::Value(r.frame.frame.origin);
  f["x"] = json::Value(r.frame.frame.x);
  f["y"] = json::Value(r.frame.frame.y);
  f["z"] = json::Value(r.frame.frame.z);
  f["bbox_min"] = json::Value(r.frame.box.min);
  f["bbox_max"] = json::Value(r.frame.box.max);
  f["z_flipped"] = r.frame.z_flipped;
  f["z_reason"] = r.frame.z_reason;
  json::Value& g = out["regions"];
  g = json::Value::object();
  g["occlusal"] = r.counts.occlusal;
  g["axial"] = r.counts.axial;
  g["margin"] = r.counts.margin;
  json::Value notes = json::Value::array();
  for (const auto& n : r.notes) notes.push_back(n);
  out["notes"] = std::move(notes);
  return out;
}

}  // namespace crownlink
