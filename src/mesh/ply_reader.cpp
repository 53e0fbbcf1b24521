// PLY parser: ascii, binary_little_endian and binary_big_endian. The vertex element needs x, y, z (any scalar
// type; other properties skipped); the face element needs a list property vertex_indices or vertex_index
// (any count/index types; polygons fan-triangulated). Other elements are skipped. Header counts are never
// trusted: binary element counts are checked against the bytes left before anything is allocated, ascii
// reservations are bounded by the bytes left, and an element without properties is skipped, not counted out.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>

namespace crownlink::mesh_parsers {
namespace {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Scalar> scalar_from_name(std::string_view s) {
  if (s == "char" || s == "int8") return Scalar::Int8;
  if (s == "uchar" || s == "uint8") return Scalar::UInt8;
  if (s == "short" || s == "int16") return Scalar::Int16;
  if (s == "ushort" || s == "uint16") return Scalar::UInt16;
  if (s == "int" || s == "int32") return Scalar::Int32;
  if (s == "uint" || s == "uint32") return Scalar::UInt32;
  if (s == "float" || s == "float32") return Scalar::Float32;
  if (s == "double" || s == "float64") return Scalar::Float64;
  return std::nullopt;
}

size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::Int8:
    case Scalar::UInt8:
      return 1;
    case Scalar::Int16:
    case Scalar::UInt16:
      return 2;
    case Scalar::Int32:
    case Scalar::UInt32:
    case Scalar::Float32:
      return 4;
    case Scalar::Float64:
      return 8;
  }
  return 1;
}

struct Property {
  std::string name;
  bool is_list = false;
  Scalar type = Scalar::Float32;  ///< the value type (the index type of a list)
  Scalar count_type = Scalar::UInt8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  int header_line = 0;
};

enum class Encoding { Ascii, BinaryLE, BinaryBE };

/// One header line split on blanks.
std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string shown(std::string_view token) {
  if (token.empty()) return "the end of the file";
  std::string s(token.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + s + (token.size() > 40 ? "...'" : "'");
}

/// Reads binary scalars with bounds checks; the caller turns a short read into a specific message.
class BinaryCursor {
 public:
  BinaryCursor(std::string_view data, size_t pos, bool swap) : data_(data), pos_(pos), swap_(swap) {}
  [[nodiscard]] std::uint64_t remaining() const { return data_.size() - pos_; }
  /// False when fewer than size(t) bytes are left.
  bool read(Scalar t, double& value) {
    const size_t n = scalar_size(t);
    if (remaining() < n) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (t) {
      case Scalar::Int8:
        value = static_cast<std::int8_t>(b[0]);
        break;
      case Scalar::UInt8:
        value = b[0];
        break;
      case Scalar::Int16: {
        std::int16_t x;
        std::memcpy(&x, b, 2);
        value = x;
        break;
      }
      case Scalar::UInt16: {
        std::uint16_t x;
        std::memcpy(&x, b, 2);
        value = x;
        break;
      }
      case Scalar::Int32: {
        std::int32_t x;
        std::memcpy(&x, b, 4);
        value = x;
        break;
      }
      case Scalar::UInt32: {
        std::uint32_t x;
        std::memcpy(&x, b, 4);
        value = x;
        break;
      }
      case Scalar::Float32: {
        float x;
        std::memcpy(&x, b, 4);
        value = x;
        break;
      }
      case Scalar::Float64: {
        double x;
        std::memcpy(&x, b, 8);
        value = x;
        break;
      }
    }
    return true;
  }
  bool skip(std::uint64_t bytes) {
    if (remaining() < bytes) return false;
    pos_ += static_cast<size_t>(bytes);
    return true;
  }

 private:
  std::string_view data_;
  size_t pos_;
  bool swap_;
};

/// Whitespace tokens of the ascii body, with line numbers.
class AsciiCursor {
 public:
  AsciiCursor(std::string_view data, size_t pos, int line) : data_(data), pos_(pos), line_(line) {}
  [[nodiscard]] std::uint64_t remaining() const { return data_.size() - pos_; }
  [[nodiscard]] int line() const { return token_line_; }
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

 private:
  std::string_view data_;
  size_t pos_;
  int line_;
  int token_line_ = 0;
};

/// The header: the encoding, the elements with their properties, and where the body starts.
struct Header {
  Encoding encoding = Encoding::Ascii;
  std::vector<Element> elements;
  size_t body = 0;    ///< byte offset of the first byte after 'end_header'
  int body_line = 0;  ///< line number of the body's first line (ascii)
};

Header parse_header(std::string_view data, const std::string& name) {
  if (data.empty()) throw InputError(name + ": the file is empty (0 bytes); re-export the mesh");
  size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= data.size()) return false;
    const size_t nl = data.find('\n', pos);
    const size_t end = nl == std::string_view::npos ? data.size() : nl;
    line = data.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl == std::string_view::npos ? data.size() : nl + 1;
    ++line_no;
    return true;
  };
  auto header_error = [&](const std::string& what) {
    return InputError(name + ": PLY header line " + std::to_string(line_no) + ": " + what);
  };
  std::string_view line;
  if (!next_line(line) || line != "ply")
    throw InputError(name + ": not a PLY file (the first line is not 'ply'); check the file or its extension");
  std::optional<Encoding> encoding;
  std::vector<Element> elements;
  bool ended = false;
  constexpr size_t kMaxHeaderBytes = 1 << 20;
  while (next_line(line)) {
    if (pos > kMaxHeaderBytes)
      throw InputError(name + ": PLY header is longer than 1 MiB without 'end_header'; the file is corrupt");
    const auto w = words(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() < 2)
        throw header_error("'format' without a format; expected ascii, binary_little_endian or binary_big_endian");
      if (w[1] == "ascii")
        encoding = Encoding::Ascii;
      else if (w[1] == "binary_little_endian")
        encoding = Encoding::BinaryLE;
      else if (w[1] == "binary_big_endian")
        encoding = Encoding::BinaryBE;
      else
        throw header_error("unknown format '" + std::string(w[1]) +
                           "'; expected ascii, binary_little_endian or binary_big_endian");
    } else if (w[0] == "element") {
      if (w.size() != 3) throw header_error("expected 'element NAME COUNT'");
      Element e;
      e.name = std::string(w[1]);
      e.header_line = line_no;
      const auto [end, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || end != w[2].data() + w[2].size())
        throw header_error("element '" + e.name + "' has count " + shown(w[2]) + ", not a non-negative integer");
      if (e.count > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
        throw header_error("element '" + e.name + "' count " + std::string(w[2]) +
                           " is more than CrownLink can index; the file is corrupt or the mesh must be decimated");
      elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (elements.empty()) throw header_error("'property' before any 'element'");
      Property p;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() != 5) throw header_error("expected 'property list COUNT_TYPE INDEX_TYPE NAME'");
        const auto ct = scalar_from_name(w[2]);
        const auto it = scalar_from_name(w[3]);
        if (!ct || !it) throw header_error("unknown property type in '" + std::string(line) + "'");
        if (*ct == Scalar::Float32 || *ct == Scalar::Float64)
          throw header_error("a list count must have an integer type, not '" + std::string(w[2]) + "'");
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(w[4]);
      } else {
        if (w.size() != 3) throw header_error("expected 'property TYPE NAME'");
        const auto t = scalar_from_name(w[1]);
        if (!t) throw header_error("unknown property type '" + std::string(w[1]) + "'");
        p.type = *t;
        p.name = std::string(w[2]);
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      throw header_error("unexpected " + shown(w[0]) + " (expected format, element, property, comment or end_header)");
    }
  }
  if (!ended)
    throw InputError(name + ": PLY header has no 'end_header'; the file is truncated or not a PLY — re-export it");
  if (!encoding) throw InputError(name + ": PLY header has no 'format' line; the file is corrupt — re-export it");
  return {*encoding, std::move(elements), pos, line_no + 1};
}

/// Which element and properties hold the mesh: the first 'vertex' element's x, y, z and the first
/// 'face' element's vertex_indices (or vertex_index) list. -1: none.
struct MeshLayout {
  int vertex_el = -1, face_el = -1;
  int px = -1, py = -1, pz = -1, pface = -1;
  /// Property k of a vertex item, value x: its coordinate if k is x, y or z.
  void set_coordinate(Vec3& v, int k, double x) const {
    if (k == px)
      v.x() = x;
    else if (k == py)
      v.y() = x;
    else if (k == pz)
      v.z() = x;
  }
};

MeshLayout find_mesh_layout(const std::vector<Element>& elements, const std::string& name) {
  MeshLayout m;
  for (int e = 0; e < static_cast<int>(elements.size()); ++e) {
    const Element& el = elements[e];
    if (el.name == "vertex" && m.vertex_el < 0) {
      m.vertex_el = e;
      for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
        const Property& p = el.properties[k];
        if (p.is_list) continue;
        if (p.name == "x") m.px = k;
        if (p.name == "y") m.py = k;
        if (p.name == "z") m.pz = k;
      }
    } else if (el.name == "face" && m.face_el < 0) {
      m.face_el = e;
      for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
        const Property& p = el.properties[k];
        if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          m.pface = k;
          break;
        }
      }
    }
  }
  if (m.vertex_el < 0) throw InputError(name + ": PLY has no 'vertex' element; the file holds no mesh");
  if (m.px < 0 || m.py < 0 || m.pz < 0)
    throw InputError(name + ": PLY 'vertex' element lacks an x, y or z property; the file holds no usable mesh");
  if (m.face_el >= 0 && m.pface < 0)
    throw InputError(name +
                     ": PLY 'face' element has no list property 'vertex_indices' (or 'vertex_index'); "
                     "the file holds no usable faces");
  return m;
}

/// The mesh as the body's items arrive: vertices checked, polygons checked and fan-triangulated.
class MeshBuilder {
 public:
  MeshBuilder(ParsedMesh& out, const std::string& name, std::uint64_t num_vertices)
      : out_(out), name_(name), num_vertices_(num_vertices) {}

  /// The current face's polygon corners (filled by the reader, then add_polygon()).
  std::vector<std::int64_t> corners;

  void add_vertex(const Vec3& v, std::uint64_t index) {
    if (!v.allFinite())
      throw InputError(name_ + ": PLY vertex " + std::to_string(index) +
                       " has a non-finite coordinate (NaN or Inf); the file is corrupt — re-export it");
    out_.mesh.vertices.push_back(v);
  }
  /// Fan-triangulates `corners`; indices are checked against the vertex count here.
  void add_polygon(std::uint64_t face_index) {
    for (const std::int64_t c : corners)
      if (c < 0 || static_cast<std::uint64_t>(c) >= num_vertices_)
        throw InputError(name_ + ": PLY face " + std::to_string(face_index) + " refers to vertex " + std::to_string(c) +
                         " but the file has " + std::to_string(num_vertices_) +
                         " vertices; the file is corrupt — re-export it");
    if (corners.size() < 3) {
      ++short_faces_;
      return;
    }
    for (size_t k = 1; k + 1 < corners.size(); ++k)
      out_.mesh.faces.push_back(
          {static_cast<int>(corners[0]), static_cast<int>(corners[k]), static_cast<int>(corners[k + 1])});
  }
  [[nodiscard]] std::int64_t to_index(double x, std::uint64_t face_index) const {
    if (!(std::floor(x) == x) || std::fabs(x) > 4.0e18)
      throw InputError(name_ + ": PLY face " + std::to_string(face_index) +
                       " has a vertex index that is not an integer; "
                       "the file is corrupt — re-export it");
    return static_cast<std::int64_t>(x);
  }
  void finish() {
    if (short_faces_ > 0)
      out_.warnings.push_back(name_ + ": ignored " + std::to_string(short_faces_) +
                              " PLY faces with fewer than 3 corners");
  }

 private:
  ParsedMesh& out_;
  const std::string& name_;
  std::uint64_t num_vertices_;
  int short_faces_ = 0;
};

void read_binary_body(std::string_view data, const Header& h, const MeshLayout& m, const std::string& name,
                      ParsedMesh& out, MeshBuilder& mesh) {
  const bool big = h.encoding == Encoding::BinaryBE;
  BinaryCursor cur(data, h.body, big != (std::endian::native == std::endian::big));
  for (int e = 0; e < static_cast<int>(h.elements.size()); ++e) {
    const Element& el = h.elements[e];
    // The fewest bytes one item can take; the header's count must fit in what is left.
    std::uint64_t min_item = 0;
    bool fixed = true;
    for (const Property& p : el.properties) {
      min_item += p.is_list ? scalar_size(p.count_type) : scalar_size(p.type);
      fixed = fixed && !p.is_list;
    }
    if (min_item > 0 && el.count > cur.remaining() / min_item)
      throw InputError(name + ": PLY header promises " + std::to_string(el.count) + " '" + el.name +
                       "' items (at least " + std::to_string(el.count * min_item) + " bytes) but only " +
                       std::to_string(cur.remaining()) + " bytes are left; the file is truncated — re-export it");
    auto early = [&](std::uint64_t item) {
      return InputError(name + ": PLY ends early in '" + el.name + "' item " + std::to_string(item) + " of " +
                        std::to_string(el.count) + "; the file is truncated — re-export it");
    };
    if (e == m.vertex_el) {
      out.mesh.vertices.reserve(el.count);  // bounded by the check above
      for (std::uint64_t i = 0; i < el.count; ++i) {
        Vec3 v = Vec3::Zero();
        for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
          const Property& p = el.properties[k];
          if (p.is_list) {
            double n = 0;
            if (!cur.read(p.count_type, n)) throw early(i);
            if (n < 0 || !cur.skip(static_cast<std::uint64_t>(n) * scalar_size(p.type))) throw early(i);
            continue;
          }
          double x = 0;
          if (!cur.read(p.type, x)) throw early(i);
          m.set_coordinate(v, k, x);
        }
        mesh.add_vertex(v, i);
      }
    } else if (e == m.face_el) {
      out.mesh.faces.reserve(el.count);  // bounded by the check above
      for (std::uint64_t i = 0; i < el.count; ++i) {
        for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
          const Property& p = el.properties[k];
          if (!p.is_list) {
            if (!cur.skip(scalar_size(p.type))) throw early(i);
            continue;
          }
          double n = 0;
          if (!cur.read(p.count_type, n)) throw early(i);
          if (n < 0)
            throw InputError(name + ": PLY face " + std::to_string(i) +
                             " has a negative corner count; the file is corrupt");
          const auto count = static_cast<std::uint64_t>(n);
          if (count > cur.remaining() / scalar_size(p.type)) throw early(i);
          if (k != m.pface) {
            cur.skip(count * scalar_size(p.type));
            continue;
          }
          mesh.corners.clear();
          for (std::uint64_t c = 0; c < count; ++c) {
            double x = 0;
            cur.read(p.type, x);  // cannot fail: the bytes were checked above
            mesh.corners.push_back(mesh.to_index(x, i));
          }
        }
        mesh.add_polygon(i);
      }
    } else if (fixed) {
      cur.skip(el.count * min_item);  // checked above
    } else {
      for (std::uint64_t i = 0; i < el.count; ++i)
        for (const Property& p : el.properties) {
          if (!p.is_list) {
            if (!cur.skip(scalar_size(p.type))) throw early(i);
            continue;
          }
          double n = 0;
          if (!cur.read(p.count_type, n) || n < 0) throw early(i);
          const auto count = static_cast<std::uint64_t>(n);
          if (count > cur.remaining() / scalar_size(p.type) || !cur.skip(count * scalar_size(p.type))) throw early(i);
        }
    }
  }
  if (cur.remaining() > 0)
    out.warnings.push_back(name + ": " + std::to_string(cur.remaining()) +
                           " bytes after the last PLY element were ignored");
}

void read_ascii_body(std::string_view data, const Header& h, const MeshLayout& m, const std::string& name,
                     ParsedMesh& out, MeshBuilder& mesh) {
  AsciiCursor cur(data, h.body, h.body_line);
  for (int e = 0; e < static_cast<int>(h.elements.size()); ++e) {
    const Element& el = h.elements[e];
    std::uint64_t item = 0;
    auto number = [&]() {
      const std::string_view t = cur.next();
      if (t.empty())
        throw InputError(name + ": PLY ends early in '" + el.name + "' item " + std::to_string(item) + " of " +
                         std::to_string(el.count) + " (line " + std::to_string(cur.line()) +
                         "); the file is truncated — re-export it");
      std::string_view digits = t;
      if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
      double x = 0;
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
      if (ec != std::errc() || end != digits.data() + digits.size())
        throw InputError(name + ": line " + std::to_string(cur.line()) + ": " + shown(t) + " in '" + el.name +
                         "' item " + std::to_string(item) + " is not a number; the PLY is malformed — re-export it");
      return x;
    };
    // Each ascii number takes at least 2 bytes (digit + separator): never reserve beyond that.
    const std::uint64_t bound = cur.remaining() / 2;
    if (e == m.vertex_el) out.mesh.vertices.reserve(std::min<std::uint64_t>(el.count, bound / 3));
    if (e == m.face_el) out.mesh.faces.reserve(std::min<std::uint64_t>(el.count, bound / 4));
    // An item without properties takes no text: its count (up to 2^31 - 1) must not drive a loop.
    if (el.properties.empty()) continue;
    for (item = 0; item < el.count; ++item) {
      Vec3 v = Vec3::Zero();
      mesh.corners.clear();
      for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
        const Property& p = el.properties[k];
        if (!p.is_list) {
          const double x = number();
          if (e == m.vertex_el) m.set_coordinate(v, k, x);
          continue;
        }
        const double n = number();
        if (!(n >= 0) || std::floor(n) != n || n > static_cast<double>(cur.remaining()))
          throw InputError(name + ": line " + std::to_string(cur.line()) + ": list length " + std::to_string(n) +
                           " in '" + el.name + "' item " + std::to_string(item) +
                           " is not a valid count; the PLY is malformed");
        const bool wanted = e == m.face_el && k == m.pface;
        for (std::uint64_t c = 0; c < static_cast<std::uint64_t>(n); ++c) {
          const double x = number();
          if (wanted) mesh.corners.push_back(mesh.to_index(x, item));
        }
      }
      if (e == m.vertex_el)
        mesh.add_vertex(v, item);
      else if (e == m.face_el)
        mesh.add_polygon(item);
    }
  }
  if (!cur.next().empty())
    out.warnings.push_back(name + ": data after the last PLY element (line " + std::to_string(cur.line()) +
                           ") was ignored");
}

}  // namespace

ParsedMesh parse_ply(std::string_view data, const std::string& name) {
  const Header header = parse_header(data, name);
  const MeshLayout layout = find_mesh_layout(header.elements, name);
  ParsedMesh out;
  out.format = header.encoding == Encoding::Ascii ? "ply-ascii" : "ply-binary";
  for (const Element& el : header.elements)
    if (el.properties.empty() && el.count > 0)
      out.warnings.push_back(name + ": PLY header line " + std::to_string(el.header_line) + ": element '" + el.name +
                             "' has " + std::to_string(el.count) + " items but no properties; skipped");
  MeshBuilder mesh(out, name, header.elements[layout.vertex_el].count);
  if (header.encoding == Encoding::Ascii)
    read_ascii_body(data, header, layout, name, out, mesh);
  else
    read_binary_body(data, header, layout, name, out, mesh);
  mesh.finish();
  return out;
}

}  // namespace crownlink::mesh_parsers
