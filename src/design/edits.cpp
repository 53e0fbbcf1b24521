#include <crownlink/core/atomic_file.h>
#include <crownlink/core/exceptions.h>
#include <crownlink/design/edits.h>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace crownlink {
namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.2f", v);
  return buf;
}

}  // namespace

std::string Edit::describe() const {
  std::ostringstream s;
  switch (anchor) {
    case Anchor::Landmark:
      s << landmark;
      break;
    case Anchor::Occlusal:
      s << "occlusal";
      break;
    case Anchor::Point:
      s << "point [" << point.x() << ", " << point.y() << ", " << point.z() << "]";
      break;
  }
  if (kind == Kind::Normal) {
    s << " " << fmt(normal) << " mm along the normal";
  } else {
    s << " move [" << fmt(move.x()) << ", " << fmt(move.y()) << ", " << fmt(move.z()) << "] mm ("
      << (move_in_local_frame ? "local" : "world") << ")";
  }
  if (radius > 0) s << ", brush " << radius << " mm";
  return s.str();
}

std::vector<Edit> edits_from_json(const json::Value& v, const std::string& source) {
  if (!v.is_array()) throw InputError(source + ": an edits file is a JSON list, e.g. [{\"at\":\"A\",\"normal\":0.5}]");
  std::vector<Edit> edits;
  const auto& items = v.as_array();
  for (size_t i = 0; i < items.size(); ++i) {
    const std::string where = source + "[" + std::to_string(i) + "]";
    const json::Value& e = items[i];
    if (!e.is_object()) throw InputError(where + ": each edit is an object with \"at\" and \"normal\" or \"move\"");
    for (const auto& [key, value] : e.as_object()) {
      (void)value;
      if (key != "at" && key != "normal" && key != "move" && key != "frame" && key != "radius")
        throw InputError(where + ": unknown key \"" + key + "\" (allowed: at, normal, move, frame, radius)");
    }
    Edit edit;
    const json::Value& at = e.at("at", where);
    if (at.is_string()) {
      const std::string& s = at.as_string();
      if (s == "occlusal") {
        edit.anchor = Edit::Anchor::Occlusal;
      } else if (s.size() == 1 && s[0] >= 'A' && s[0] <= 'D') {
        edit.anchor = Edit::Anchor::Landmark;
        edit.landmark = s[0];
      } else {
        throw InputError(where + ".at: unknown landmark \"" + s +
                         "\" (use \"A\", \"B\", \"C\", \"D\", \"occlusal\" or [x,y,z])");
      }
    } else if (at.is_array()) {
      edit.anchor = Edit::Anchor::Point;
      edit.point = at.as_vec3(where + ".at");
    } else {
      throw InputError(where + ".at must be \"A\"..\"D\", \"occlusal\" or [x, y, z]");
    }
    const json::Value* normal = e.find("normal");
    const json::Value* move = e.find("move");
    if ((normal != nullptr) == (move != nullptr))
      throw InputError(where + ": give exactly one of \"normal\" (mm) or \"move\" ([dx,dy,dz] mm)");
    if (normal != nullptr) {
      edit.kind = Edit::Kind::Normal;
      edit.normal = normal->as_number(where + ".normal");
      if (std::abs(edit.normal) > 5.0)
        throw InputError(where + ".normal: " + std::to_string(edit.normal) + " mm is beyond ±5 mm: not a crown edit");
    } else {
      edit.kind = Edit::Kind::Move;
      edit.move = move->as_vec3(where + ".move");
      if (edit.move.norm() > 5.0) throw InputError(where + ".move: longer than 5 mm: not a crown edit");
    }
    if (const json::Value* frame = e.find("frame")) {
      const std::string& f = frame->as_string(where + ".frame");
      if (f == "local")
        edit.move_in_local_frame = true;
      else if (f == "world")
        edit.move_in_local_frame = false;
      else
        throw InputError(where + ".frame must be \"local\" or \"world\", not \"" + f + "\"");
      if (edit.kind != Edit::Kind::Move) throw InputError(where + ".frame only applies to \"move\"");
    }
    if (const json::Value* radius = e.find("radius")) {
      edit.radius = radius->as_number(where + ".radius");
      if (edit.radius < 0 || edit.radius > 10)
        throw InputError(where + ".radius must be between 0 and 10 mm, not " + std::to_string(edit.radius));
    }
    edits.push_back(edit);
  }
  return edits;
}

json::Value edits_to_json(const std::vector<Edit>& edits) {
  json::Value list = json::Value::array();
  for (const Edit& e : edits) {
    json::Value o = json::Value::object();
    switch (e.anchor) {
      case Edit::Anchor::Landmark:
        o["at"] = std::string(1, e.landmark);
        break;
      case Edit::Anchor::Occlusal:
        o["at"] = "occlusal";
        break;
      case Edit::Anchor::Point:
        o["at"] = json::Value(e.point);
        break;
    }
    if (e.kind == Edit::Kind::Normal) {
      o["normal"] = e.normal;
    } else {
      o["move"] = json::Value(e.move);
      o["frame"] = e.move_in_local_frame ? "local" : "world";
    }
    if (e.radius > 0) o["radius"] = e.radius;
    list.push_back(std::move(o));
  }
  return list;
}

std::vector<Edit> read_edits_file(const std::string& path) {
  return edits_from_json(json::parse_file(path), path);
}

}  // namespace crownlink
