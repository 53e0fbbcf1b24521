#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_params.h>

#include <cmath>
#include <sstream>

namespace crownlink {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

void check_range(const ThicknessRange& r, const std::string& name) {
  require(std::isfinite(r.lo) && std::isfinite(r.hi), name + " must be finite");
  require(r.lo > 0, name + " must start above 0 mm, not at " + num(r.lo));
  require(r.lo < r.hi, name + " is [" + num(r.lo) + ", " + num(r.hi) + "]: its lower end must be below its upper end");
  require(r.hi <= 10, name + " ends at " + num(r.hi) + " mm: more than 10 mm is not a crown");
}

void check_lattice(const std::array<int, 3>& c, const std::string& name) {
  for (int n : c) require(n >= 1 && n <= 40, name + " cells must each be between 1 and 40, not " + std::to_string(n));
}

std::array<int, 3> lattice_from(const json::Value& v, const std::string& what) {
  if (v.is_number()) {
    const int n = v.as_int(what);
    return {n, n, n};
  }
  const auto& a = v.as_array(what);
  if (a.size() != 3) throw InputError(what + " must be [l, m, n] or one integer");
  return {a[0].as_int(what + "[0]"), a[1].as_int(what + "[1]"), a[2].as_int(what + "[2]")};
}

ThicknessRange range_from(const json::Value& v, const std::string& what) {
  const auto& a = v.as_array(what);
  if (a.size() != 2) throw InputError(what + " must be [lo, hi] in mm");
  return {a[0].as_number(what + "[0]"), a[1].as_number(what + "[1]")};
}

}  // namespace

const char* to_string(LinkageMode m) {
  switch (m) {
    case LinkageMode::None:
      return "none";
    case LinkageMode::Proportional:
      return "proportional";
    case LinkageMode::Limited:
      return "limited";
  }
  return "?";
}
const char* to_string(LoopVariant v) {
  return v == LoopVariant::Paper ? "paper" : "crownlink";
}
const char* to_string(InitialScaling s) {
  switch (s) {
    case InitialScaling::Paper:
      return "paper";
    case InitialScaling::PerSide:
      return "per-side";
    case InitialScaling::Offset:
      return "offset";
  }
  return "offset";
}

void DesignParams::validate() const {
  check_range(ranges.axial, "axial_range");
  check_range(ranges.occlusal, "occlusal_range");
  require(std::isfinite(margin_band) && margin_band >= 0 && margin_band <= 5,
          "margin_band must be between 0 and 5 mm, not " + num(margin_band));
  require(std::isfinite(steep_occlusal_angle) && steep_occlusal_angle > 0 && steep_occlusal_angle <= 180,
          "steep_occlusal_angle must be above 0 and at most 180 degrees (180 = off), not " + num(steep_occlusal_angle));
  require(std::isfinite(transition_band) && transition_band >= 0 && transition_band <= 5,
          "transition_band must be between 0 and 5 mm (0 = off), not " + num(transition_band));
  require(std::isfinite(cement_gap) && cement_gap >= 0 && cement_gap <= 0.5,
          "cement_gap must be between 0 and 0.5 mm, not " + num(cement_gap));
  require(std::isfinite(d_axial) && d_axial > 0 && d_axial <= 4,
          "d_axial must be above 0 and at most 4 mm, not " + num(d_axial));
  require(std::isfinite(d_occlusion) && d_occlusion > 0 && d_occlusion <= 5,
          "d_occlusion must be above 0 and at most 5 mm, not " + num(d_occlusion));
  require(abutment_smoothing_iterations >= 0 && abutment_smoothing_iterations <= 1000,
          "smoothing_iterations must be between 0 and 1000, not " + std::to_string(abutment_smoothing_iterations));
  check_lattice(crown_lattice, "crown_lattice");
  check_lattice(local_lattice, "local_lattice");
  require(max_iterations >= 0 && max_iterations <= 1000,
          "max_iterations must be between 0 and 1000, not " + std::to_string(max_iterations));
  require(std::isfinite(max_abutment_reduction) && max_abutment_reduction >= 0 && max_abutment_reduction <= 5,
          "max_abutment_reduction must be between 0 and 5 mm, not " + num(max_abutment_reduction));
  require(std::isfinite(brush_falloff_exponent) && brush_falloff_exponent > 0 && brush_falloff_exponent <= 10,
          "brush_falloff_exponent must be in (0, 10]");
  require(std::isfinite(insertion_taper) && insertion_taper >= 0 && insertion_taper <= 15,
          "insertion_taper must be between 0 and 15 degrees, not " + num(insertion_taper));
}

std::vector<std::string> params_without_effect(const DesignParams& p) {
  std::vector<std::string> keys;
  const bool ours = p.loop == LoopVariant::CrownLink;
  if (ours && p.initial_scaling == InitialScaling::Offset) keys.insert(keys.end(), {"d_axial", "d_occlusion"});
  if (ours) keys.insert(keys.end(), {"smoothing_iterations", "local_lattice", "linkage"});
  if (!p.path_of_insertion) keys.emplace_back("insertion_taper");
  return keys;
}

std::string params_without_effect_warning(const DesignParams& p) {
  const json::Value set = params_to_json(p), defaults = params_to_json(DesignParams{});
  std::string loop_keys, taper;
  int loop_count = 0;
  for (const std::string& key : params_without_effect(p)) {
    if (set.at(key) == defaults.at(key)) continue;
    const std::string named = key + " " + json::dump(set.at(key), -1);
    if (key == "insertion_taper") {
      taper = named + " does nothing without \"path_of_insertion\": true";
    } else {
      loop_keys += (loop_count > 0 ? ", " : "") + named;
      ++loop_count;
    }
  }
  std::string out;
  if (loop_count > 0)
    out = loop_keys + (loop_count == 1 ? " does" : " do") +
          " not change the design with \"loop\": \"crownlink\", which places the abutment from the crown and the "
          "thickness ranges (" +
          (loop_count == 1 ? "it sets" : "they set") + " the paper's loop, \"loop\": \"paper\")";
  if (!taper.empty()) out += (out.empty() ? "" : "; ") + taper;
  return out.empty() ? out : "params: " + out;
}

json::Value params_to_json(const DesignParams& p) {
  json::Value o = json::Value::object();
  o["axial_range"] = json::Value(json::Value::Array{p.ranges.axial.lo, p.ranges.axial.hi});
  o["occlusal_range"] = json::Value(json::Value::Array{p.ranges.occlusal.lo, p.ranges.occlusal.hi});
  o["margin_band"] = p.margin_band;
  o["steep_occlusal_angle"] = p.steep_occlusal_angle;
  o["transition_band"] = p.transition_band;
  o["cement_gap"] = p.cement_gap;
  o["d_axial"] = p.d_axial;
  o["d_occlusion"] = p.d_occlusion;
  o["smoothing_iterations"] = p.abutment_smoothing_iterations;
  o["crown_lattice"] = json::Value(json::Value::Array{p.crown_lattice[0], p.crown_lattice[1], p.crown_lattice[2]});
  o["local_lattice"] = json::Value(json::Value::Array{p.local_lattice[0], p.local_lattice[1], p.local_lattice[2]});
  o["linkage"] = to_string(p.linkage);
  o["loop"] = to_string(p.loop);
  o["initial_scaling"] = to_string(p.initial_scaling);
  o["max_iterations"] = p.max_iterations;
  o["max_abutment_reduction"] = p.max_abutment_reduction;
  o["brush_falloff_exponent"] = p.brush_falloff_exponent;
  o["path_of_insertion"] = p.path_of_insertion;
  o["insertion_taper"] = p.insertion_taper;
  return o;
}

DesignParams params_from_json(const json::Value& v, const DesignParams& base, const std::string& source) {
  if (!v.is_object()) throw InputError(source + ": a params file is a JSON object, e.g. {\"d_axial\": 1.25}");
  DesignParams p = base;
  for (const auto& [key, value] : v.as_object()) {
    const std::string what = source + "." + key;
    if (key == "axial_range")
      p.ranges.axial = range_from(value, what);
    else if (key == "occlusal_range")
      p.ranges.occlusal = range_from(value, what);
    else if (key == "margin_band")
      p.margin_band = value.as_number(what);
    else if (key == "steep_occlusal_angle")
      p.steep_occlusal_angle = value.as_number(what);
    else if (key == "transition_band")
      p.transition_band = value.as_number(what);
    else if (key == "cement_gap")
      p.cement_gap = value.as_number(what);
    else if (key == "d_axial")
      p.d_axial = value.as_number(what);
    else if (key == "d_occlusion")
      p.d_occlusion = value.as_number(what);
    else if (key == "smoothing_iterations")
      p.abutment_smoothing_iterations = value.as_int(what);
    else if (key == "crown_lattice")
      p.crown_lattice = lattice_from(value, what);
    else if (key == "local_lattice")
      p.local_lattice = lattice_from(value, what);
    else if (key == "max_iterations")
      p.max_iterations = value.as_int(what);
    else if (key == "max_abutment_reduction")
      p.max_abutment_reduction = value.as_number(what);
    else if (key == "brush_falloff_exponent")
      p.brush_falloff_exponent = value.as_number(what);
    else if (key == "path_of_insertion")
      p.path_of_insertion = value.as_bool(what);
    else if (key == "insertion_taper")
      p.insertion_taper = value.as_number(what);
    else if (key == "linkage") {
      const std::string& s = value.as_string(what);
      if (s == "none")
        p.linkage = LinkageMode::None;
      else if (s == "proportional")
        p.linkage = LinkageMode::Proportional;
      else if (s == "limited")
        p.linkage = LinkageMode::Limited;
      else
        throw InputError(what + " must be \"none\", \"proportional\" or \"limited\", not \"" + s + "\"");
    } else if (key == "loop") {
      const std::string& s = value.as_string(what);
      if (s == "paper")
        p.loop = LoopVariant::Paper;
      else if (s == "crownlink")
        p.loop = LoopVariant::CrownLink;
      else
        throw InputError(what + " must be \"paper\" or \"crownlink\", not \"" + s + "\"");
    } else if (key == "initial_scaling") {
      const std::string& s = value.as_string(what);
      if (s == "paper")
        p.initial_scaling = InitialScaling::Paper;
      else if (s == "per-side")
        p.initial_scaling = InitialScaling::PerSide;
      else if (s == "offset")
        p.initial_scaling = InitialScaling::Offset;
      else
        throw InputError(what + " must be \"paper\", \"per-side\" or \"offset\", not \"" + s + "\"");
    } else {
      throw InputError(source + ": unknown parameter \"" + key +
                       "\" (known: axial_range, occlusal_range, margin_band, steep_occlusal_angle, transition_band, "
                       "cement_gap, d_axial, d_occlusion, "
                       "smoothing_iterations, crown_lattice, local_lattice, linkage, loop, initial_scaling, "
                       "max_iterations, max_abutment_reduction, brush_falloff_exponent, path_of_insertion, "
                       "insertion_taper)");
    }
  }
  try {
    p.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return p;
}

ClassifyOptions classify_options(const DesignParams& params) {
  ClassifyOptions co;
  co.margin_band = params.margin_band;
  co.steep_occlusal_angle = params.steep_occlusal_angle;
  co.transition_band = params.transition_band;
  return co;
}

DesignParams read_params_file(const std::string& path) {
  return params_from_json(json::parse_file(path), {}, path);
}

}  // namespace crownlink
