#include <crownlink/core/exceptions.h>
#include <crownlink/frame/landmarks.h>

#include <filesystem>
#include <string>

namespace crownlink {

Landmarks landmarks_from_json(const json::Value& value, std::string_view source) {
  const std::string src(source);
  if (!value.is_object()) throw InputError(src + ": landmarks must be a JSON object {\"A\": [x,y,z], ...}");
  const json::Value* holder = &value;
  if (const json::Value* inner = value.find("landmarks"); inner && !value.find("A")) {
    if (!inner->is_object()) throw InputError(src + ": \"landmarks\" must be an object {\"A\": [x,y,z], ...}");
    holder = inner;
  }
  Landmarks l;
  for (int i = 0; i < 4; ++i) {
    const std::string name = Landmarks::name(i);
    const json::Value* p = holder->find(name);
    if (!p) throw InputError(src + ": landmark \"" + name + "\" is missing (need A, B, C and D as [x, y, z] in mm)");
    l[i] = p->as_vec3(src + ": landmark " + name);
  }
  return l;
}

Landmarks read_landmarks(const std::string& path) {
  return landmarks_from_json(json::parse_file(path), path);
}

std::string sidecar_path(const std::string& mesh_path) {
  return std::filesystem::path(mesh_path).replace_extension(".json").string();
}

std::optional<Landmarks> read_sidecar_landmarks(const std::string& mesh_path) {
  const std::string path = sidecar_path(mesh_path);
  std::error_code ec;
  if (path == mesh_path || !std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  const json::Value v = json::parse_file(path);
  const json::Value* inner = v.find("landmarks");
  if (!inner) return std::nullopt;
  return landmarks_from_json(*inner, path);
}

json::Value landmarks_to_json(const Landmarks& landmarks) {
  json::Value v = json::Value::object();
  for (int i = 0; i < 4; ++i) v[Landmarks::name(i)] = json::Value(landmarks[i]);
  return v;
}

}  // namespace crownlink
