// STL parser: binary (80-byte header, uint32 count, 50 bytes per triangle) and ASCII (solid/facet/...).
// A binary file may start with "solid" too: ASCII is tried first for such files and binary taken when the
// ASCII parse fails and the size matches the binary layout (or the bytes are clearly not text).
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace crownlink::mesh_parsers {
namespace {

constexpr std::uint64_t kHeaderBytes = 84;
constexpr std::uint64_t kTriangleBytes = 50;

std::uint32_t get_u32_le(const char* p) {
  std::uint32_t x = 0;
  for (int k = 3; k >= 0; --k) x = (x << 8) | static_cast<unsigned char>(p[k]);
  return x;
}
float get_f32_le(const char* p) {
  return std::bit_cast<float>(get_u32_le(p));
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

bool starts_with_solid(std::string_view data) {
  size_t i = 0;
  while (i < data.size() && i < 256 && std::isspace(static_cast<unsigned char>(data[i]))) ++i;
  return data.size() - i >= 5 && iequals(data.substr(i, 5), "solid");
}

/// True when the bytes after the 80-byte header contain something no text file holds (NUL, control bytes).
bool looks_binary(std::string_view data) {
  const size_t end = std::min<size_t>(data.size(), 80 + 4096);
  for (size_t i = std::min<size_t>(80, data.size()); i < end; ++i) {
    const auto c = static_cast<unsigned char>(data[i]);
    if (c < 32 && c != '\n' && c != '\r' && c != '\t' && c != '\f' && c != '\v') return true;
  }
  return false;
}

ParsedMesh parse_binary(std::string_view data, const std::string& name) {
  const std::uint64_t size = data.size();
  if (size < kHeaderBytes)
    throw InputError(name + ": too short for a binary STL (" + std::to_string(size) +
                     " bytes; the header alone is 84); the file is truncated or not an STL — re-export it");
  const std::uint64_t count = get_u32_le(data.data() + 80);
  const std::uint64_t expected = kHeaderBytes + kTriangleBytes * count;  // <= 84 + 50·(2^32-1): fits in 64 bits
  if (expected != size)
    throw InputError(name + ": binary STL header says " + std::to_string(count) + " triangles (" +
                     std::to_string(expected) + " bytes) but the file has " + std::to_string(size) +
                     " bytes; the file is truncated or corrupt — re-export it");
  if (count > static_cast<std::uint64_t>(std::numeric_limits<int>::max() / 3))
    throw InputError(name + ": " + std::to_string(count) +
                     " triangles is more than CrownLink can index; decimate the mesh");
  ParsedMesh out;
  out.format = "stl-binary";
  out.mesh.vertices.reserve(3 * count);  // safe: count is bounded by the file size checked above
  out.mesh.faces.reserve(count);
  const char* p = data.data() + kHeaderBytes;
  for (std::uint64_t t = 0; t < count; ++t, p += kTriangleBytes) {
    const int base = out.mesh.num_vertices();
    for (int c = 0; c < 3; ++c) {
      const char* q =
          p + 12 + 12 * static_cast<std::ptrdiff_t>(c);  // skip the stored normal: it is recomputed where needed
      const Vec3 v(get_f32_le(q), get_f32_le(q + 4), get_f32_le(q + 8));
      if (!v.allFinite())
        throw InputError(name + ": triangle " + std::to_string(t) +
                         " has a non-finite coordinate (NaN or Inf); the file is corrupt — re-export it");
      out.mesh.vertices.push_back(v);
    }
    out.mesh.faces.push_back({base, base + 1, base + 2});
  }
  return out;
}

/// Whitespace tokenizer that counts lines.
class Tokens {
 public:
  explicit Tokens(std::string_view data) : data_(data) {}
  /// Next token or an empty view at the end.
  std::string_view next() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    token_line_ = line_;
    return data_.substr(start, pos_ - start);
  }
  void skip_line() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  }
  [[nodiscard]] int line() const { return token_line_; }

 private:
  std::string_view data_;
  size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

std::string shown(std::string_view token) {
  if (token.empty()) return "the end of the file";
  std::string s(token.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + s + (token.size() > 40 ? "...'" : "'");
}

ParsedMesh parse_ascii(std::string_view data, const std::string& name) {
  ParsedMesh out;
  out.format = "stl-ascii";
  Tokens tokens(data);
  auto fail = [&](const std::string& what) -> InputError {
    return InputError(name + ": line " + std::to_string(tokens.line()) + ": " + what);
  };
  auto early = [&](const char* inside) -> InputError {
    return InputError(name + ": ASCII STL ends early at line " + std::to_string(tokens.line()) + " (" + inside +
                      "); the file is truncated — re-export it");
  };
  auto expect = [&](std::string_view word, const char* inside) {
    const std::string_view t = tokens.next();
    if (t.empty()) throw early(inside);
    if (!iequals(t, word))
      throw fail("expected '" + std::string(word) + "', found " + shown(t) +
                 "; the ASCII STL is malformed — re-export it");
  };
  auto number = [&](const char* after) {
    std::string_view t = tokens.next();
    if (t.empty()) throw early("inside a facet");
    std::string_view digits = t;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    double x = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
    if (ec != std::errc() || end != digits.data() + digits.size())
      throw fail(shown(t) + " after '" + after + "' is not a number; the ASCII STL is malformed — re-export it");
    return x;
  };

  tokens.next();       // "solid"
  tokens.skip_line();  // the solid's name
  std::vector<Vec3> loop;
  bool in_solid = true;
  for (;;) {
    const std::string_view t = tokens.next();
    if (t.empty()) {
      if (in_solid)
        out.warnings.push_back(name +
                               ": ASCII STL has no 'endsolid' at the end; the file may be truncated "
                               "(all complete facets were read)");
      break;
    }
    if (!in_solid) {
      if (!iequals(t, "solid"))
        throw fail("expected 'solid' or the end of the file after 'endsolid', found " + shown(t) +
                   "; the ASCII STL is malformed — re-export it");
      tokens.skip_line();
      in_solid = true;
      continue;
    }
    if (iequals(t, "endsolid")) {
      tokens.skip_line();
      in_solid = false;
      continue;
    }
    if (!iequals(t, "facet"))
      throw fail("expected 'facet' or 'endsolid', found " + shown(t) + "; the ASCII STL is malformed — re-export it");
    expect("normal", "inside a facet");
    for (int k = 0; k < 3; ++k) number("normal");
    expect("outer", "inside a facet");
    expect("loop", "inside a facet");
    loop.clear();
    for (;;) {
      const std::string_view w = tokens.next();
      if (w.empty()) throw early("inside a facet, expected 'vertex' or 'endloop'");
      if (iequals(w, "endloop")) break;
      if (!iequals(w, "vertex"))
        throw fail("expected 'vertex' or 'endloop', found " + shown(w) + "; the ASCII STL is malformed — re-export it");
      const int line = tokens.line();
      Vec3 v;
      for (int k = 0; k < 3; ++k) v[k] = number("vertex");
      if (!v.allFinite())
        throw InputError(name + ": line " + std::to_string(line) +
                         ": a vertex has a non-finite coordinate (NaN or Inf); the file is corrupt — re-export it");
      loop.push_back(v);
    }
    expect("endfacet", "inside a facet, expected 'endfacet'");
    if (loop.size() < 3)
      throw fail("a facet has " + std::to_string(loop.size()) +
                 " vertices (at least 3 needed); the ASCII STL is malformed — re-export it");
    if (out.mesh.vertices.size() + loop.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
      throw fail("too many vertices for CrownLink to index; decimate the mesh");
    const int base = out.mesh.num_vertices();
    out.mesh.vertices.insert(out.mesh.vertices.end(), loop.begin(), loop.end());
    for (int k = 1; k + 1 < static_cast<int>(loop.size()); ++k)
      out.mesh.faces.push_back({base, base + k, base + k + 1});
  }
  return out;
}

}  // namespace

ParsedMesh parse_stl(std::string_view data, const std::string& name) {
  if (data.empty()) throw InputError(name + ": the file is empty (0 bytes); re-export the mesh");
  if (!starts_with_solid(data)) return parse_binary(data, name);
  // A binary STL whose 80-byte header happens to start with "solid" fails the ASCII parse or, when its
  // bytes hold no newline, reads as a solid without facets.
  const bool size_matches =
      data.size() >= kHeaderBytes && data.size() == kHeaderBytes + kTriangleBytes * get_u32_le(data.data() + 80);
  const bool binary_like = size_matches || looks_binary(data);
  try {
    ParsedMesh ascii = parse_ascii(data, name);
    if (ascii.mesh.faces.empty() && binary_like) return parse_binary(data, name);
    return ascii;
  } catch (const InputError&) {
    if (binary_like) return parse_binary(data, name);
    throw;
  }
}

}  // namespace crownlink::mesh_parsers
