// Wavefront OBJ parser: 'v x y z [w ...]' and 'f' lines whose corners are v, v/vt, v//vn or v/vt/vn,
// 1-based, negative = relative to the vertices defined so far. Polygons are fan-triangulated; every other
// line (vt, vn, g, o, s, usemtl, mtllib, l, p, comments) is ignored.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>

#include <charconv>
#include <cstdint>
#include <limits>

namespace crownlink::mesh_parsers {
namespace {

std::string shown(std::string_view token) {
  std::string s(token.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + s + (token.size() > 40 ? "...'" : "'");
}

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

ParsedMesh parse_obj(std::string_view data, const std::string& name) {
  if (data.empty()) throw InputError(name + ": the file is empty (0 bytes); re-export the mesh");
  ParsedMesh out;
  out.format = "obj";
  int line_no = 0;
  int short_faces = 0;
  // Positive indices beyond the vertices read so far are legal only if defined later: checked at the end.
  std::int64_t forward_index = 0;
  int forward_line = 0;
  std::vector<std::int64_t> corners;
  size_t pos = 0;
  auto fail = [&](const std::string& what) {
    return InputError(name + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (pos < data.size()) {
    const size_t nl = data.find('\n', pos);
    const size_t end = nl == std::string_view::npos ? data.size() : nl;
    std::string_view line = data.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    size_t i = 0;
    auto next = [&]() {
      while (i < line.size() && is_blank(line[i])) ++i;
      const size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      return line.substr(start, i - start);
    };
    const std::string_view key = next();
    if (key == "v") {
      Vec3 v;
      for (int k = 0; k < 3; ++k) {
        const std::string_view t = next();
        if (t.empty())
          throw fail("a 'v' line needs 3 coordinates, found " + std::to_string(k) +
                     "; the OBJ is malformed — re-export it");
        std::string_view digits = t;
        if (digits.front() == '+') digits.remove_prefix(1);
        double x = 0;
        const auto [e, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
        if (ec != std::errc() || e != digits.data() + digits.size())
          throw fail(shown(t) + " in a 'v' line is not a number; the OBJ is malformed — re-export it");
        v[k] = x;
      }
      if (!v.allFinite())
        throw fail("a vertex has a non-finite coordinate (NaN or Inf); the file is corrupt — re-export it");
      if (out.mesh.vertices.size() >= static_cast<size_t>(std::numeric_limits<int>::max()))
        throw fail("too many vertices for CrownLink to index; decimate the mesh");
      out.mesh.vertices.push_back(v);
    } else if (key == "f") {
      corners.clear();
      for (std::string_view t = next(); !t.empty(); t = next()) {
        const std::string_view index = t.substr(0, t.find('/'));
        std::int64_t k = 0;
        const auto [e, ec] = std::from_chars(index.data(), index.data() + index.size(), k);
        const bool whole = !index.empty() && e == index.data() + index.size();
        if (whole && ec == std::errc::result_out_of_range)
          throw fail("vertex index " + shown(index) + " is out of range; the OBJ is corrupt — re-export it");
        if (!whole || ec != std::errc())
          throw fail(shown(t) + " in an 'f' line is not a vertex index; the OBJ is malformed — re-export it");
        const auto defined = static_cast<std::int64_t>(out.mesh.vertices.size());
        if (k == 0)
          throw fail("vertex index 0 in an 'f' line (OBJ indices start at 1); the OBJ is malformed — re-export it");
        if (k < 0) {
          if (k < -defined)  // not -k > defined: -k overflows for INT64_MIN
            throw fail("relative vertex index " + std::to_string(k) + " but only " + std::to_string(defined) +
                       " vertices are defined before it; the OBJ is corrupt — re-export it");
          k = defined + k;
        } else {
          if (k > std::numeric_limits<int>::max())
            throw fail("vertex index " + std::to_string(k) + " is out of range; the OBJ is corrupt — re-export it");
          if (k > defined && k > forward_index) {
            forward_index = k;
            forward_line = line_no;
          }
          k -= 1;
        }
        corners.push_back(k);
      }
      if (corners.size() < 3) {
        ++short_faces;
        continue;
      }
      for (size_t c = 1; c + 1 < corners.size(); ++c)
        out.mesh.faces.push_back(
            {static_cast<int>(corners[0]), static_cast<int>(corners[c]), static_cast<int>(corners[c + 1])});
    }
  }
  const auto total = static_cast<std::int64_t>(out.mesh.vertices.size());
  if (forward_index > total)
    throw InputError(name + ": line " + std::to_string(forward_line) + ": a face refers to vertex " +
                     std::to_string(forward_index) + " but the file has " + std::to_string(total) +
                     " vertices; the OBJ is corrupt — re-export it");
  if (short_faces > 0)
    out.warnings.push_back(name + ": ignored " + std::to_string(short_faces) + " OBJ faces with fewer than 3 corners");
  return out;
}

}  // namespace crownlink::mesh_parsers
