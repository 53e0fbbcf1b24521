// Mesh reading and writing: round trips of every format, every documented bad-input message, the
// cleaning told in warnings, and the real teeth's documented counts.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_io.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>
#include <utility>

#include "test_helpers.h"

namespace crownlink {
namespace {

// Substring checks on messages (GoogleMock is not linked into the tests).
struct Substrings {
  std::vector<std::string> keys;
};
Substrings HasSubstr(const std::string& key) {
  return {{key}};
}
template <typename... T>
Substrings AllOf(const T&... parts) {
  Substrings all;
  (all.keys.insert(all.keys.end(), parts.keys.begin(), parts.keys.end()), ...);
  return all;
}
::testing::AssertionResult contains_all(const std::string& text, const Substrings& s) {
  for (const std::string& k : s.keys)
    if (text.find(k) == std::string::npos)
      return ::testing::AssertionFailure() << "'" << text << "' lacks '" << k << "'";
  return ::testing::AssertionSuccess();
}
#define EXPECT_HAS(text, matcher) EXPECT_TRUE(contains_all((text), (matcher)))

// ---- raw file builders (formats we do not write, and malformed files) -----------------------------------

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <typename T>
void put(std::string& out, T value, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

/// Binary STL of a mesh with an arbitrary 80-byte header and (optionally) a lying triangle count.
std::string stl_binary(const TriMesh& m, const std::string& header = "test", std::int64_t count = -1) {
  std::string out = header;
  out.resize(80, ' ');
  put<std::uint32_t>(out, static_cast<std::uint32_t>(count < 0 ? m.num_faces() : count));
  for (const Triangle& f : m.faces) {
    for (int k = 0; k < 3; ++k) put<float>(out, 0.0f);
    for (int c : f)
      for (int k = 0; k < 3; ++k) put<float>(out, static_cast<float>(m.vertices[c][k]));
    put<std::uint16_t>(out, 0);
  }
  return out;
}

std::string stl_ascii(const TriMesh& m) {
  std::ostringstream s;
  s.precision(17);
  s << "solid test object\n";
  for (const Triangle& f : m.faces) {
    s << "  facet normal 0 0 1\n    outer loop\n";
    for (int c : f)
      s << "      vertex " << m.vertices[c].x() << " " << m.vertices[c].y() << " " << m.vertices[c].z() << "\n";
    s << "    endloop\n  endfacet\n";
  }
  s << "endsolid test object\n";
  return s.str();
}

/// PLY with extra vertex properties (normal, colour, a list), faces with uchar/uint lists plus an extra
/// int property, and an extra element before and after. quads = true writes the faces of a quad-mesh
/// as given (each Triangle pair is not merged: we write polygons from `polys`).
std::string ply(const TriMesh& m, const std::string& encoding, const std::vector<std::vector<int>>* polys = nullptr) {
  const bool ascii = encoding == "ascii";
  const bool be = encoding == "binary_big_endian";
  std::vector<std::vector<int>> faces;
  if (polys)
    faces = *polys;
  else
    for (const Triangle& f : m.faces) faces.push_back({f[0], f[1], f[2]});
  std::ostringstream h;
  h << "ply\r\nformat " << encoding << " 1.0\ncomment made by test_mesh_io\n"
    << "element material 2\nproperty uchar id\nproperty list uchar float rgb\n"
    << "element vertex " << m.num_vertices() << "\n"
    << "property double x\nproperty float nx\nproperty float y\nproperty short tag\nproperty double z\n"
    << "property uchar red\nproperty list uchar int extra\n"
    << "element face " << faces.size() << "\nproperty int flags\nproperty list uchar uint vertex_indices\n"
    << "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  std::string out = h.str();
  if (ascii) {
    std::ostringstream s;
    s.precision(17);
    s << "0 3 0.5 0.5 0.5\n1 0\n";
    for (const Vec3& p : m.vertices) s << p.x() << " 0.1 " << p.y() << " -7 " << p.z() << " 200 2 5 6\n";
    for (const auto& f : faces) {
      s << "9 " << f.size();
      for (int c : f) s << " " << c;
      s << "\n";
    }
    s << "0 1\n";
    return out + s.str();
  }
  put<std::uint8_t>(out, 0, be);
  put<std::uint8_t>(out, 3, be);
  for (int k = 0; k < 3; ++k) put<float>(out, 0.5f, be);
  put<std::uint8_t>(out, 1, be);
  put<std::uint8_t>(out, 0, be);
  for (const Vec3& p : m.vertices) {
    put<double>(out, p.x(), be);
    put<float>(out, 0.1f, be);
    put<float>(out, static_cast<float>(p.y()), be);
    put<std::int16_t>(out, -7, be);
    put<double>(out, p.z(), be);
    put<std::uint8_t>(out, 200, be);
    put<std::uint8_t>(out, 1, be);
    put<std::int32_t>(out, 42, be);
  }
  for (const auto& f : faces) {
    put<std::int32_t>(out, 9, be);
    put<std::uint8_t>(out, static_cast<std::uint8_t>(f.size()), be);
    for (int c : f) put<std::uint32_t>(out, static_cast<std::uint32_t>(c), be);
  }
  put<std::int32_t>(out, 0, be);
  put<std::int32_t>(out, 1, be);
  return out;
}

std::string obj(const TriMesh& m) {
  std::ostringstream s;
  s.precision(17);
  s << "# test\nmtllib x.mtl\no thing\n";
  for (const Vec3& p : m.vertices) s << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  s << "vt 0 0\nvn 0 0 1\ns off\n";
  int i = 0;
  for (const Triangle& f : m.faces) {
    switch (i++ % 4) {
      case 0:
        s << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
        break;
      case 1:
        s << "f " << f[0] + 1 << "/1 " << f[1] + 1 << "/1 " << f[2] + 1 << "/1\n";
        break;
      case 2:
        s << "f " << f[0] + 1 << "//1 " << f[1] + 1 << "//1 " << f[2] + 1 << "//1\n";
        break;
      default: {
        const int n = m.num_vertices();  // negative: relative to the vertices defined so far
        s << "f " << f[0] - n << "/1/1 " << f[1] - n << "/1/1 " << f[2] - n << "/1/1\n";
      }
    }
  }
  return s.str();
}

/// Runs read_mesh on `bytes` written to a file called `name` and returns the InputError message ("" if none).
std::string read_error(const std::string& name, const std::string& bytes, const ReadOptions& options = {}) {
  const std::string path = test::temp_dir() + "/" + name;
  write_bytes(path, bytes);
  try {
    read_mesh(path, options);
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
    EXPECT_HAS(what, HasSubstr(path)) << "message does not name the file";
    return what;
  }
  return "";
}

ReadResult read_bytes_as(const std::string& name, const std::string& bytes, const ReadOptions& options = {}) {
  const std::string path = test::temp_dir() + "/" + name;
  write_bytes(path, bytes);
  return read_mesh(path, options);
}

bool contains_warning(const ReadResult& r, const std::string& key) {
  for (const auto& w : r.warnings)
    if (w.find(key) != std::string::npos) return true;
  return false;
}

/// Same faces in the same order with the same corner positions (to `tol`).
void expect_same_geometry(const TriMesh& a, const TriMesh& b, double tol) {
  ASSERT_EQ(a.num_faces(), b.num_faces());
  for (int f = 0; f < a.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      ASSERT_LE((a.vertices[a.faces[f][k]] - b.vertices[b.faces[f][k]]).norm(), tol) << "face " << f << " corner " << k;
}

TriMesh tooth_sized_sphere() {
  return test::icosphere(5.0, 2, Vec3(1, 2, 3));
}

// ---- round trips ------------------------------------------------------------------------------------------

TEST(MeshIo, BinaryStlRoundTripWeldsCorners) {
  const TriMesh m = tooth_sized_sphere();
  const std::string path = test::temp_dir() + "/sphere.stl";
  write_stl(m, path);
  EXPECT_EQ(std::filesystem::file_size(path), 84u + 50u * m.faces.size());
  const ReadResult r = read_mesh(path);
  EXPECT_EQ(r.format, "stl-binary");
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices());  // welded back to shared vertices
  expect_same_geometry(m, r.mesh, 1e-5);               // float32 in the file
}

TEST(MeshIo, WrittenStlHasHeaderAndUnitNormals) {
  const TriMesh m = test::box(Vec3(0, 0, 0), Vec3(10, 10, 10));
  const std::string path = test::temp_dir() + "/box.stl";
  write_stl(m, path);
  const std::string bytes = read_bytes(path);
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // a binary header must not look like ASCII STL
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  EXPECT_EQ(count, 12u);
  for (int f = 0; f < 12; ++f) {
    float n[3];
    std::memcpy(n, bytes.data() + 84 + 50 * static_cast<std::ptrdiff_t>(f), 12);
    const Triangle& t = m.faces[f];
    const Vec3 expected = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized();
    EXPECT_NEAR(Vec3(n[0], n[1], n[2]).dot(expected), 1.0, 1e-6);
  }
}

TEST(MeshIo, PlyRoundTripIsExact) {
  TriMesh m = tooth_sized_sphere();
  m.vertices[0] += Vec3(1e-9, 0, 0);  // survives: PLY is written in double
  const std::string path = test::temp_dir() + "/sphere.ply";
  write_ply(m, path);
  const ReadResult r = read_mesh(path);
  EXPECT_EQ(r.format, "ply-binary");
  EXPECT_TRUE(r.warnings.empty());
  ASSERT_EQ(r.mesh.num_vertices(), m.num_vertices());
  EXPECT_EQ(r.mesh.faces, m.faces);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.mesh.vertices[v], m.vertices[v]);
}

TEST(MeshIo, WriteMeshByExtension) {
  const TriMesh m = tooth_sized_sphere();
  const std::string dir = test::temp_dir();
  write_mesh(m, dir + "/a.STL");
  write_mesh(m, dir + "/a.Ply");
  EXPECT_EQ(read_mesh(dir + "/a.STL").format, "stl-binary");
  EXPECT_EQ(read_mesh(dir + "/a.Ply").format, "ply-binary");
  try {
    write_mesh(m, dir + "/a.obj");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), AllOf(HasSubstr("a.obj"), HasSubstr("unknown extension"), HasSubstr(".stl")));
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.obj"));
}

TEST(MeshIo, WriteRejectsBadIndexAndUnwritablePath) {
  TriMesh m = tooth_sized_sphere();
  EXPECT_THROW(write_stl(m, "/nonexistent-folder-crownlink/x.stl"), IoError);
  m.faces.push_back({0, 1, 100000});
  try {
    write_ply(m, test::temp_dir() + "/bad.ply");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), AllOf(HasSubstr("refers to vertex 100000"), HasSubstr("bad.ply")));
  }
}

TEST(MeshIo, WriteRejectsANonFiniteVertexAndKeepsThePreviousFile) {
  const TriMesh good = tooth_sized_sphere();
  TriMesh bad = good;
  bad.vertices[3].y() = std::numeric_limits<double>::quiet_NaN();
  for (const char* name : {"/nan.stl", "/nan.ply"}) {
    const std::string path = test::temp_dir() + name;
    write_mesh(good, path);
    const std::string before = read_bytes(path);
    try {
      write_mesh(bad, path);
      ADD_FAILURE() << name << ": a NaN vertex was written";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "cannot write " + path + ": vertex 3 is not finite");
    }
    EXPECT_EQ(read_bytes(path), before) << name;
  }
}

TEST(MeshIo, AsciiStlRoundTrip) {
  const TriMesh m = tooth_sized_sphere();
  const ReadResult r = read_bytes_as("sphere.stl", stl_ascii(m));
  EXPECT_EQ(r.format, "stl-ascii");
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices());
  expect_same_geometry(m, r.mesh, 1e-12);
}

TEST(MeshIo, AsciiStlPolygonFacetsAndMultipleSolids) {
  const std::string text =
      "solid a\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 10 0 0\n   vertex 10 10 0\n"
      "   vertex 0 10 0\n  endloop\n endfacet\nendsolid a\nSOLID b\nFACET NORMAL 0 0 1 OUTER LOOP VERTEX 20 0 0 "
      "VERTEX 25 0 0 VERTEX 25 5 0 ENDLOOP ENDFACET ENDSOLID b\n";
  const ReadResult r = read_bytes_as("quad.stl", text, ReadOptions{.keep_largest_component = false});
  EXPECT_EQ(r.format, "stl-ascii");
  EXPECT_EQ(r.mesh.num_faces(), 3);  // quad fanned into 2 + one triangle
  EXPECT_EQ(r.mesh.num_vertices(), 7);
}

TEST(MeshIo, BinaryStlWhoseHeaderStartsWithSolid) {
  const TriMesh m = tooth_sized_sphere();
  const ReadResult r = read_bytes_as("solid.stl", stl_binary(m, "solid exported by a careless program"));
  EXPECT_EQ(r.format, "stl-binary");
  EXPECT_EQ(r.mesh.num_faces(), m.num_faces());
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices());
}

TEST(MeshIo, PlyAsciiAndBigEndianWithExtraPropertiesAndElements) {
  const TriMesh m = tooth_sized_sphere();
  for (const std::string enc : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    SCOPED_TRACE(enc);
    const ReadResult r = read_bytes_as("sphere.ply", ply(m, enc));
    EXPECT_EQ(r.format, enc == "ascii" ? "ply-ascii" : "ply-binary");
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    ASSERT_EQ(r.mesh.num_vertices(), m.num_vertices());
    EXPECT_EQ(r.mesh.faces, m.faces);
    for (int v = 0; v < m.num_vertices(); ++v) {
      EXPECT_EQ(r.mesh.vertices[v].x(), m.vertices[v].x());          // double in the file
      EXPECT_NEAR(r.mesh.vertices[v].y(), m.vertices[v].y(), 1e-5);  // float in the file
      EXPECT_EQ(r.mesh.vertices[v].z(), m.vertices[v].z());
    }
  }
}

TEST(MeshIo, PlyPolygonsAreFanTriangulated) {
  // A cube of 6 quads (8 vertices) must read as 12 triangles, closed, with volume 1000.
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back((i & 1) * 10.0, ((i >> 1) & 1) * 10.0, ((i >> 2) & 1) * 10.0);
  const std::vector<std::vector<int>> quads = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                               {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const std::string enc : {"ascii", "binary_big_endian"}) {
    const ReadResult r = read_bytes_as("cube.ply", ply(m, enc, &quads));
    EXPECT_EQ(r.mesh.num_faces(), 12);
    const MeshFacts f = compute_facts(r.mesh);
    EXPECT_TRUE(f.watertight);
    EXPECT_NEAR(f.volume, 1000.0, 1e-9);
  }
}

TEST(MeshIo, PlyIntegerCoordinatesAndVertexIndexName) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty int x\nproperty uchar y\nproperty short z\n"
      "element face 1\nproperty list ushort short vertex_index\nend_header\n0 0 0\n10 0 0\n0 10 0\n3 0 1 2\n";
  const ReadResult r = read_bytes_as("tri.ply", text);
  ASSERT_EQ(r.mesh.num_faces(), 1);
  EXPECT_EQ(r.mesh.vertices[1], Vec3(10, 0, 0));
}

TEST(MeshIo, PlyElementsWithoutPropertiesAreSkipped) {
  // Items without properties take no bytes, so their count is not bounded by the file's size. An ascii
  // element of 2^31 - 1 such items was counted out one by one: 2 s of reading (15 s under ASan, a fuzzer's
  // slow unit; tests/fuzz/regressions/ply/). In either encoding it is skipped at once, with a warning that
  // names it, before, between or after the mesh's elements.
  const std::string vertices = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string faces = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string empty = "element empty 2147483647\n";
  const std::string ascii_body = "0 0 0\n10 0 0\n0 10 0\n3 0 1 2\n";
  std::string binary_body;
  auto put_le32 = [&](std::uint32_t x) {
    for (int k = 0; k < 4; ++k) binary_body.push_back(static_cast<char>((x >> (8 * k)) & 0xff));
  };
  for (const float c : {0.0f, 0.0f, 0.0f, 10.0f, 0.0f, 0.0f, 0.0f, 10.0f, 0.0f})
    put_le32(std::bit_cast<std::uint32_t>(c));
  binary_body.push_back(3);
  for (const std::uint32_t i : {0u, 1u, 2u}) put_le32(i);
  for (const bool ascii : {true, false}) {
    const std::string format = ascii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
    const std::string& body = ascii ? ascii_body : binary_body;
    for (const std::string& header : {empty + vertices + faces, vertices + empty + faces, vertices + faces + empty}) {
      SCOPED_TRACE(format + header);
      const ReadResult r = read_bytes_as("tri.ply", "ply\n" + format + header + "end_header\n" + body);
      ASSERT_EQ(r.warnings.size(), 1u);
      EXPECT_NE(r.warnings[0].find("element 'empty' has 2147483647 items but no properties; skipped"),
                std::string::npos)
          << r.warnings[0];
      ASSERT_EQ(r.mesh.num_faces(), 1);
      EXPECT_EQ(r.mesh.vertices[2], Vec3(0, 10, 0));
    }
  }
}

TEST(MeshIo, ObjRoundTripWithAllCornerForms) {
  const TriMesh m = tooth_sized_sphere();
  const ReadResult r = read_bytes_as("sphere.obj", obj(m));
  EXPECT_EQ(r.format, "obj");
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  ASSERT_EQ(r.mesh.num_vertices(), m.num_vertices());
  EXPECT_EQ(r.mesh.faces, m.faces);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.mesh.vertices[v], m.vertices[v]);
}

TEST(MeshIo, ObjPolygonsAndForwardReferences) {
  // A face may name vertices defined after it; a pentagon becomes 3 triangles.
  const std::string text = "f 1 2 3 4 5\nv 0 0 0\nv 10 0 0\nv 12 8 0\nv 5 12 0\nv -2 8 0\nl 1 2\n";
  const ReadResult r = read_bytes_as("penta.obj", text);
  EXPECT_EQ(r.mesh.num_faces(), 3);
  EXPECT_EQ(compute_facts(r.mesh).boundary_loops.at(0).vertex_count, 5);
}

// ---- bad input: every message names the file and says what is wrong ---------------------------------------

TEST(MeshIoErrors, MissingFolderUnknownExtensionEmpty) {
  const std::string dir = test::temp_dir();
  EXPECT_THROW(
      {
        try {
          read_mesh(dir + "/none.stl");
        } catch (const InputError& e) {
          EXPECT_HAS(e.what(), AllOf(HasSubstr("none.stl"), HasSubstr("no such file")));
          throw;
        }
      },
      InputError);
  std::filesystem::create_directories(dir + "/folder.stl");
  try {
    read_mesh(dir + "/folder.stl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), HasSubstr("is a folder"));
  }
  EXPECT_HAS(read_error("mesh.3ds", "abc"), HasSubstr("unknown extension '.3ds'"));
  EXPECT_HAS(read_error("noext", "abc"), HasSubstr("unknown extension"));
  for (const char* name : {"e.stl", "e.ply", "e.obj"}) EXPECT_HAS(read_error(name, ""), HasSubstr("empty"));
}

TEST(MeshIoErrors, FileLargerThanTheLimit) {
  ReadOptions options;
  options.max_file_bytes = 100;
  EXPECT_HAS(read_error("big.stl", stl_binary(tooth_sized_sphere()), options), HasSubstr("limit"));
}

TEST(MeshIoErrors, BadWeldTolerance) {
  ReadOptions options;
  options.weld_tolerance = -0.1;
  EXPECT_HAS(read_error("w.stl", stl_binary(tooth_sized_sphere()), options), HasSubstr("weld tolerance"));
}

namespace {
/// read_mesh(path)'s InputError message, read as user nobody when this runs as root (whom permissions do
/// not stop): in a forked child that gives up root first. "(read)" when it reads, "(skip)" when it cannot
/// become nobody.
std::string read_error_as_a_user(const std::string& path) {
  if (::geteuid() != 0) {
    try {
      (void)read_mesh(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(read)";
  }
  int out[2];
  if (::pipe(out) != 0) return "(skip)";
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(out[0]);
    std::string message = "(skip)";
    if (::setgid(65534) == 0 && ::setuid(65534) == 0) {
      try {
        (void)read_mesh(path);
        message = "(read)";
      } catch (const InputError& e) {
        message = e.what();
      }
    }
    const ssize_t written = ::write(out[1], message.data(), message.size());
    ::_exit(written == static_cast<ssize_t>(message.size()) ? 0 : 1);
  }
  ::close(out[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(out[0], buffer, sizeof buffer)) > 0;) message.append(buffer, static_cast<size_t>(n));
  ::close(out[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  return message.empty() ? "(skip)" : message;
}
}  // namespace

TEST(MeshIoErrors, UnreadableFile) {
  // A folder anyone may enter, holding a file no one may read, and a folder only its owner may enter.
  namespace fs = std::filesystem;
  const std::string base = test::temp_dir();
  for (fs::path p = base; !p.empty() && p != p.parent_path(); p = p.parent_path())
    if ((fs::status(p).permissions() & fs::perms::others_exec) == fs::perms::none)
      GTEST_SKIP() << p << " does not let other users through (a private TMPDIR)";
  const std::string open_dir = base + "/open-folder", shut_dir = base + "/shut-folder";
  fs::create_directories(open_dir);
  fs::create_directories(shut_dir);
  fs::permissions(open_dir, fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec);
  const std::string locked = open_dir + "/locked.stl", hidden = shut_dir + "/tooth.stl";
  write_bytes(locked, stl_binary(tooth_sized_sphere()));
  write_bytes(hidden, stl_binary(tooth_sized_sphere()));
  fs::permissions(locked, fs::perms::none);
  fs::permissions(shut_dir, fs::perms::owner_all);
  const std::string unreadable = read_error_as_a_user(locked);
  if (unreadable == "(skip)") GTEST_SKIP() << "running as root and cannot become user nobody";
  EXPECT_EQ(unreadable, locked + ": cannot open for reading (Permission denied); check the file's permissions");
  EXPECT_EQ(read_error_as_a_user(hidden),
            hidden + ": cannot look at the file (Permission denied); check the permissions of the folders on its path");
}

TEST(MeshIoErrors, StlWithoutFaces) {
  EXPECT_HAS(read_error("zero.stl", stl_binary(TriMesh{})), HasSubstr("no faces"));
  EXPECT_HAS(read_error("empty-solid.stl", "solid x\nendsolid x\n"), HasSubstr("no faces"));
}

TEST(MeshIoErrors, BinaryStlCountDoesNotMatchSize) {
  const TriMesh m = tooth_sized_sphere();
  std::string bytes = stl_binary(m);
  bytes.resize(bytes.size() - 7);
  EXPECT_HAS(read_error("cut.stl", bytes), AllOf(HasSubstr("says 320 triangles"), HasSubstr("truncated")));
  EXPECT_HAS(read_error("extra.stl", stl_binary(m) + "xyz"), HasSubstr("but the file has"));
  // 2^32-1 triangles in a 84-byte file: the size check must be done in 64 bits, before any allocation.
  const std::string huge = read_error("huge.stl", stl_binary(TriMesh{}, "bin", 0xffffffffll));
  EXPECT_HAS(huge, AllOf(HasSubstr("4294967295 triangles"), HasSubstr("214748364834 bytes")));
  EXPECT_HAS(read_error("short.stl", std::string(40, '\x01')), HasSubstr("too short"));
}

TEST(MeshIoErrors, AsciiStlEndsEarlyOrHasBadNumbers) {
  std::string text = stl_ascii(tooth_sized_sphere());
  EXPECT_HAS(read_error("cut.stl", text.substr(0, text.size() / 2)), HasSubstr("ends early"));
  std::string bad = text;
  bad.replace(bad.find("vertex ") + 7, 1, "x");
  EXPECT_HAS(read_error("bad.stl", bad), AllOf(HasSubstr("line 4"), HasSubstr("not a number")));
  std::string nonan = text;
  nonan.replace(nonan.find("vertex ") + 7, 1, "nan ");
  EXPECT_HAS(read_error("nan.stl", nonan), HasSubstr("non-finite"));
  EXPECT_HAS(read_error("word.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendfacet\n"),
             AllOf(HasSubstr("line 5"), HasSubstr("expected 'vertex'")));
  EXPECT_HAS(
      read_error("two.stl", "solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 endloop endfacet\n"),
      HasSubstr("2 vertices"));
  // Complete facets but no endsolid: read, with a warning that the file may be truncated.
  const ReadResult r = read_bytes_as("noend.stl", text.substr(0, text.rfind("endsolid")));
  EXPECT_TRUE(contains_warning(r, "endsolid"));
}

TEST(MeshIoErrors, NonFiniteCoordinates) {
  TriMesh m = tooth_sized_sphere();
  m.vertices[5].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_HAS(read_error("nan.stl", stl_binary(m)), AllOf(HasSubstr("non-finite"), HasSubstr("triangle")));
  m.vertices[5].y() = std::numeric_limits<double>::infinity();
  EXPECT_HAS(read_error("inf.stl", stl_binary(m)), HasSubstr("non-finite"));
  EXPECT_HAS(read_error("inf.ply", ply(m, "binary_little_endian")),
             AllOf(HasSubstr("vertex 5"), HasSubstr("non-finite")));
  EXPECT_HAS(read_error("inf.ply", ply(m, "ascii")), HasSubstr("non-finite"));
  EXPECT_HAS(read_error("inf.obj", obj(m)), AllOf(HasSubstr("line 9"), HasSubstr("non-finite")));
}

TEST(MeshIoErrors, PlyHeaderProblems) {
  EXPECT_HAS(read_error("a.ply", "plx\nformat ascii 1.0\n"), HasSubstr("not a PLY"));
  EXPECT_HAS(read_error("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"),
             HasSubstr("end_header"));
  EXPECT_HAS(read_error("a.ply", "ply\nelement vertex 0\nend_header\n"), HasSubstr("no 'format'"));
  EXPECT_HAS(read_error("a.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"), HasSubstr("unknown format"));
  EXPECT_HAS(read_error("a.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"), HasSubstr("line 3"));
  EXPECT_HAS(read_error("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n"),
             HasSubstr("unknown property type"));
  EXPECT_HAS(read_error("a.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nend_header\n"),
             HasSubstr("more than CrownLink can index"));
  EXPECT_HAS(
      read_error("a.ply",
                 "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n"),
      HasSubstr("lacks an x, y or z"));
  EXPECT_HAS(read_error("a.ply",
                        "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"),
             HasSubstr("no 'vertex' element"));
  EXPECT_HAS(read_error("a.ply",
                        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int corners\nend_header\n0 0 0\n"),
             HasSubstr("vertex_indices"));
  EXPECT_HAS(read_error("cloud.ply",
                        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n0 0 0\n1 1 1\n"),
             AllOf(HasSubstr("2 vertices but no faces"), HasSubstr("point cloud")));
}

TEST(MeshIoErrors, PlyPromisesMoreThanTheFileHolds) {
  const TriMesh m = tooth_sized_sphere();
  std::string bytes = ply(m, "binary_little_endian");
  EXPECT_HAS(read_error("cut.ply", bytes.substr(0, bytes.size() - 9)), HasSubstr("truncated"));
  EXPECT_HAS(read_error("cut.ply", bytes.substr(0, bytes.size() / 2)), HasSubstr("truncated"));
  // A header promising two billion vertices in a tiny file: rejected before any allocation.
  const std::string giant =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 2000000000\n"
      "property list uchar int vertex_indices\nend_header\n" +
      std::string(100, '\0');
  EXPECT_HAS(read_error("giant.ply", giant), AllOf(HasSubstr("promises 2000000000 'vertex'"), HasSubstr("100 bytes")));
  const std::string giant_ascii =
      "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n0 0 0\n";
  EXPECT_HAS(read_error("giant.ply", giant_ascii), AllOf(HasSubstr("ends early"), HasSubstr("item 1 of 2000000000")));
  // A face list length larger than what is left.
  std::string list =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  for (int k = 0; k < 9; ++k) put<float>(list, 1.0f * k, true);
  put<std::uint32_t>(list, 0xffffffffu, true);
  EXPECT_HAS(read_error("list.ply", list + std::string(12, '\0')),
             AllOf(HasSubstr("ends early"), HasSubstr("'face' item 0")));
}

TEST(MeshIoErrors, PlyAsciiEndsEarlyOrHasBadNumbers) {
  const TriMesh m = tooth_sized_sphere();
  const std::string text = ply(m, "ascii");
  EXPECT_HAS(read_error("cut.ply", text.substr(0, text.size() - 40)), HasSubstr("ends early"));
  std::string bad = text;
  bad.replace(bad.find("end_header\n") + 11 + 2, 1, "q");  // "0 q 0.5 ..." in the material element
  EXPECT_HAS(read_error("bad.ply", bad), AllOf(HasSubstr("not a number"), HasSubstr("'material' item 0")));
  std::string frac =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n";
  EXPECT_HAS(read_error("frac.ply", frac), HasSubstr("not an integer"));
}

TEST(MeshIoErrors, PlyIndexOutOfRange) {
  TriMesh m = tooth_sized_sphere();
  m.faces[7][1] = m.num_vertices();
  for (const std::string enc : {"ascii", "binary_little_endian"})
    EXPECT_HAS(read_error("oob.ply", ply(m, enc)),
               AllOf(HasSubstr("face 7 refers to vertex 162"), HasSubstr("162 vertices")));
  m.faces[7][1] = -1;
  EXPECT_HAS(read_error("neg.ply", ply(m, "ascii")), HasSubstr("refers to vertex -1"));
}

TEST(MeshIoErrors, ObjBadIndicesAndNumbers) {
  const std::string tri = "v 0 0 0\nv 10 0 0\nv 0 10 0\n";
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 4\n"),
             AllOf(HasSubstr("line 4"), HasSubstr("refers to vertex 4"), HasSubstr("3 vertices")));
  EXPECT_HAS(read_error("a.obj", tri + "f 0 1 2\n"), AllOf(HasSubstr("line 4"), HasSubstr("index 0")));
  EXPECT_HAS(read_error("a.obj", tri + "f -1 -2 -4\n"),
             AllOf(HasSubstr("relative vertex index -4"), HasSubstr("only 3")));
  // The smallest int64: negating it overflowed (a UBSan finding of fuzz_obj).
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 -9223372036854775808\n"),
             AllOf(HasSubstr("relative vertex index -9223372036854775808"), HasSubstr("only 3")));
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 -9223372036854775809\n"), HasSubstr("out of range"));
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 99999999999999999999/1\n"), HasSubstr("out of range"));
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 x\n"), HasSubstr("not a vertex index"));
  EXPECT_HAS(read_error("a.obj", tri + "f 1 2 99999999999\n"), HasSubstr("out of range"));
  EXPECT_HAS(read_error("a.obj", "v 0 0\nf 1 1 1\n"), AllOf(HasSubstr("line 1"), HasSubstr("needs 3 coordinates")));
  EXPECT_HAS(read_error("a.obj", "v 0 0 1,5\n"), AllOf(HasSubstr("'1,5'"), HasSubstr("not a number")));
  EXPECT_HAS(read_error("a.obj", tri), HasSubstr("no faces"));
}

// ---- cleaning, told in warnings ---------------------------------------------------------------------------

TEST(MeshIoCleaning, ZeroAreaFacesAreDroppedAndCounted) {
  TriMesh m = tooth_sized_sphere();
  m.faces.push_back({0, 0, 1});                                    // repeated corner
  m.vertices.emplace_back(0.5 * (m.vertices[0] + m.vertices[1]));  // collinear with 0 and 1
  m.faces.push_back({0, 1, m.num_vertices() - 1});
  const ReadResult r = read_bytes_as("degen.ply", ply(m, "binary_little_endian"));
  EXPECT_TRUE(contains_warning(r, "dropped 2 zero-area faces (1 with a repeated corner, 1 with collinear corners)"));
  EXPECT_EQ(r.mesh.num_faces(), 320);
  TriMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  flat.faces = {{0, 1, 2}, {2, 1, 0}};
  EXPECT_HAS(read_error("flat.stl", stl_binary(flat)),
             AllOf(HasSubstr("all 2 faces have zero area"), HasSubstr("nothing is left")));
}

TEST(MeshIoCleaning, BowTieVertexIsSplit) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {-10, 0, 0}, {-10, -10, 0}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};  // two triangles touching at vertex 0 only
  const ReadResult r = read_bytes_as("bowtie.ply", ply(m, "ascii"), ReadOptions{.keep_largest_component = false});
  EXPECT_TRUE(contains_warning(r, "not manifold")) << (r.warnings.empty() ? "" : r.warnings.front());
  EXPECT_TRUE(contains_warning(r, "split 1 vertices"));
  EXPECT_EQ(r.mesh.num_vertices(), 6);
  const MeshFacts f = compute_facts(r.mesh);
  EXPECT_TRUE(f.manifold);
  EXPECT_EQ(f.components, 2);
  ReadOptions strict;
  strict.repair_non_manifold = false;
  EXPECT_HAS(read_error("bowtie.ply", ply(m, "ascii"), strict),
             AllOf(HasSubstr("not manifold"), HasSubstr("1 vertices joining")));
}

TEST(MeshIoCleaning, FinOnAnEdgeIsDroppedAndDuplicatesRemoved) {
  TriMesh m = test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2);
  const Triangle f0 = m.faces[0];
  m.vertices.emplace_back(5, 5, 5);  // a fin inside the box on the edge (f0[0], f0[1])
  m.faces.push_back({f0[0], f0[1], m.num_vertices() - 1});
  m.faces.push_back({f0[2], f0[1], f0[0]});  // duplicate of face 0 (reversed)
  const ReadResult r = read_bytes_as("fin.ply", ply(m, "binary_little_endian"));
  EXPECT_TRUE(contains_warning(r, "dropped 1 duplicate faces and 1 extra faces on non-manifold edges"))
      << (r.warnings.empty() ? "" : r.warnings.front());
  const MeshFacts f = compute_facts(r.mesh);
  EXPECT_TRUE(f.watertight);
  EXPECT_NEAR(f.volume, 1000.0, 1e-9);
}

TEST(MeshIoCleaning, TooManyNonManifoldFacesAreRejected) {
  // 30 triangles all sharing one edge: no surface to keep.
  TriMesh m;
  m.vertices = {{0, 0, 0}, {0, 0, 10}};
  for (int i = 0; i < 30; ++i) {
    m.vertices.emplace_back(10 * std::cos(i * 0.2), 10 * std::sin(i * 0.2), 5);
    m.faces.push_back({0, 1, i + 2});
  }
  EXPECT_HAS(read_error("book.stl", stl_binary(m)),
             AllOf(HasSubstr("28 of 30 faces"), HasSubstr("cannot be repaired")));
}

TEST(MeshIoCleaning, NonManifoldEdgesAreRepairedUpToATenthOfTheFaces) {
  // Fins (a triangle on an edge of the sphere, its apex inside) make edges of three faces; the repair
  // drops one face per such edge. Dropping up to a tenth of the faces is a repair, more is refused.
  auto with_fins = [](int fins) {
    TriMesh m = tooth_sized_sphere();
    std::set<std::pair<int, int>> used;
    for (size_t f = 0; f < m.faces.size() && static_cast<int>(used.size()) < fins; ++f) {
      const Triangle t = m.faces[f];
      const std::pair<int, int> edge{std::min(t[0], t[1]), std::max(t[0], t[1])};
      if (!used.insert(edge).second) continue;
      m.vertices.emplace_back(0.8 * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0);
      m.faces.push_back({t[1], t[0], m.num_vertices() - 1});
    }
    return m;
  };
  const ReadResult ok = read_bytes_as("fins.ply", ply(with_fins(30), "binary_little_endian"));  // 30 of 350
  EXPECT_TRUE(contains_warning(ok, "30 extra faces on non-manifold edges"))
      << (ok.warnings.empty() ? "" : ok.warnings.front());
  EXPECT_TRUE(compute_facts(ok.mesh).watertight);
  EXPECT_HAS(read_error("fins.ply", ply(with_fins(40), "binary_little_endian")),  // 40 of 360
             AllOf(HasSubstr("40 of 360 faces"), HasSubstr("cannot be repaired")));
}

TEST(MeshIoCleaning, LargestComponentIsKept) {
  const TriMesh big = test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2);   // 48 faces
  const TriMesh small = test::box(Vec3(20, 0, 0), Vec3(22, 2, 2), 1);  // 12 faces
  const TriMesh both = test::concatenate(small, big);
  const ReadResult r = read_bytes_as("two.stl", stl_binary(both));
  EXPECT_EQ(r.mesh.num_faces(), 48);
  EXPECT_EQ(r.mesh.num_vertices(), big.num_vertices());
  EXPECT_TRUE(
      contains_warning(r, "2 separate components (faces: 48, 12); kept the largest (48 faces), dropped 12 faces"));
  const MeshFacts f = compute_facts(r.mesh);
  EXPECT_NEAR(f.volume, 1000.0, 1e-6);
  ReadOptions all;
  all.keep_largest_component = false;
  const ReadResult r2 = read_bytes_as("two.stl", stl_binary(both), all);
  EXPECT_EQ(r2.mesh.num_faces(), 60);
  EXPECT_TRUE(contains_warning(r2, "all kept"));
}

TEST(MeshIoCleaning, UnitsThatAreNotMillimetres) {
  const TriMesh metres = test::icosphere(0.005, 1);  // a 10 mm ball written in metres
  const ReadResult r = read_bytes_as("m.ply", ply(metres, "binary_little_endian"));
  EXPECT_TRUE(contains_warning(r, "probably in metres")) << (r.warnings.empty() ? "" : r.warnings.front());
  const TriMesh inches = test::icosphere(0.2, 1);
  EXPECT_TRUE(contains_warning(read_bytes_as("in.ply", ply(inches, "binary_little_endian")), "inches"));
  const TriMesh microns = test::icosphere(5000.0, 1);
  EXPECT_TRUE(contains_warning(read_bytes_as("um.ply", ply(microns, "binary_little_endian")), "micrometres"));
  // 0.6 across: inches (15 mm) rather than centimetres (6 mm); 0.002 across fits no unit.
  const TriMesh small = test::icosphere(0.3 / std::sqrt(3.0), 1);
  EXPECT_TRUE(contains_warning(read_bytes_as("cm.ply", ply(small, "binary_little_endian")), "probably in inches"));
  const TriMesh tiny = test::icosphere(0.001 / std::sqrt(3.0), 1);
  EXPECT_TRUE(
      contains_warning(read_bytes_as("tiny.ply", ply(tiny, "binary_little_endian")), "probably in metres or inches"));
  const TriMesh arch = test::icosphere(500.0, 1);
  EXPECT_TRUE(
      contains_warning(read_bytes_as("arch.ply", ply(arch, "binary_little_endian")), "too large for one tooth"));
  EXPECT_TRUE(read_bytes_as("mm.ply", ply(tooth_sized_sphere(), "binary_little_endian")).warnings.empty());
}

TEST(MeshIoCleaning, InconsistentAndInwardOrientationIsFixed) {
  TriMesh m = tooth_sized_sphere();
  for (int f : {3, 50, 51, 200}) std::swap(m.faces[f][1], m.faces[f][2]);
  const ReadResult r = read_bytes_as("mixed.ply", ply(m, "binary_little_endian"));
  EXPECT_TRUE(contains_warning(r, "flipped 4 faces to agree"));
  EXPECT_EQ(r.mesh.faces, tooth_sized_sphere().faces);

  TriMesh inward = tooth_sized_sphere();
  for (auto& f : inward.faces) std::swap(f[1], f[2]);
  const ReadResult r2 = read_bytes_as("inward.stl", stl_binary(inward));
  EXPECT_TRUE(contains_warning(r2, "faced inward (negative volume)"));
  EXPECT_GT(compute_facts(r2.mesh).volume, 0.0);

  TriMesh dome = test::hemisphere(5.0, 8, 32);
  for (auto& f : dome.faces) std::swap(f[1], f[2]);
  const ReadResult r3 = read_bytes_as("dome.obj", obj(dome));
  EXPECT_TRUE(contains_warning(r3, "open mesh faced inward"));
  EXPECT_EQ(r3.mesh.faces, test::hemisphere(5.0, 8, 32).faces);

  ReadOptions keep;
  keep.fix_orientation = false;
  EXPECT_EQ(read_bytes_as("inward.ply", ply(inward, "ascii"), keep).mesh.faces, inward.faces);
}

TEST(MeshIoCleaning, WeldToleranceClosesCracks) {
  TriMesh m = tooth_sized_sphere();
  std::string bytes = stl_binary(m);
  // Nudge the first corner of every triangle by ~1e-4 mm: exact welding leaves cracks.
  for (int f = 0; f < m.num_faces(); ++f) {
    float x;
    std::memcpy(&x, bytes.data() + 84 + 50 * static_cast<std::ptrdiff_t>(f) + 12, 4);
    x += 1e-4f;
    std::memcpy(bytes.data() + 84 + 50 * static_cast<std::ptrdiff_t>(f) + 12, &x, 4);
  }
  ReadOptions exact;
  exact.keep_largest_component = false;
  EXPECT_FALSE(compute_facts(read_bytes_as("crack.stl", bytes, exact).mesh).closed);
  ReadOptions welded;
  welded.weld_tolerance = 1e-3;
  const ReadResult r = read_bytes_as("crack.stl", bytes, welded);
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices());
  EXPECT_TRUE(compute_facts(r.mesh).watertight);
  EXPECT_TRUE(r.warnings.empty());  // STL corners are always welded: nothing to tell
  // A PLY's vertices are its own; welding them is a repair, and told.
  TriMesh split = m;
  const int n = split.num_vertices();
  split.vertices.reserve(2 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Vec3 beside = split.vertices[i] + Vec3(2e-4, 0, 0);
    split.vertices.push_back(beside);
  }
  for (int f = 0; f < split.num_faces(); f += 2) split.faces[f][0] += n;
  const ReadResult p = read_bytes_as("crack.ply", ply(split, "binary_little_endian"), welded);
  EXPECT_EQ(p.mesh.num_vertices(), m.num_vertices());
  EXPECT_TRUE(compute_facts(p.mesh).watertight);
  EXPECT_TRUE(contains_warning(p, "vertices closer than 0.001 mm")) << (p.warnings.empty() ? "" : p.warnings.front());
}

TEST(MeshIoCleaning, UnusedVerticesAreToldAndDropped) {
  TriMesh m = tooth_sized_sphere();
  m.vertices.emplace_back(100, 100, 100);
  const ReadResult r = read_bytes_as("unused.obj", obj(m));
  EXPECT_TRUE(contains_warning(r, "1 vertices are used by no face"));
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices() - 1);
}

TEST(MeshIo, ReadFromMemoryMatchesFile) {
  const TriMesh m = tooth_sized_sphere();
  const ReadResult r = read_mesh_from_memory(stl_binary(m), "mem.stl");
  EXPECT_EQ(r.mesh.num_vertices(), m.num_vertices());
  try {
    read_mesh_from_memory("junk", "mem.stl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_HAS(e.what(), AllOf(HasSubstr("mem.stl"), HasSubstr("too short")));
  }
  try {
    read_mesh_from_memory("", "mem.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "mem.ply: the file is empty (0 bytes); re-export the mesh");
  }
}

/// Every prefix and many corruptions of a good file give a result or an InputError: never a crash.
TEST(MeshIo, TruncationsAndCorruptionsNeverCrash) {
  const TriMesh m = test::icosphere(5.0, 0);
  const std::vector<std::pair<std::string, std::string>> files = {{"f.stl", stl_binary(m)},
                                                                  {"f.stl", stl_ascii(m)},
                                                                  {"f.ply", ply(m, "ascii")},
                                                                  {"f.ply", ply(m, "binary_little_endian")},
                                                                  {"f.ply", ply(m, "binary_big_endian")},
                                                                  {"f.obj", obj(m)}};
  std::uint32_t state = 12345;
  for (const auto& [name, bytes] : files) {
    for (size_t n = 0; n <= bytes.size(); n += std::max<size_t>(1, bytes.size() / 97)) {
      try {
        read_mesh_from_memory(std::string_view(bytes).substr(0, n), name);
      } catch (const InputError&) {
      }
    }
    for (int trial = 0; trial < 200; ++trial) {
      std::string b = bytes;
      for (int k = 0; k < 4; ++k) {
        state = state * 1664525u + 1013904223u;
        b[state % b.size()] = static_cast<char>(state >> 24);
      }
      try {
        const ReadResult r = read_mesh_from_memory(b, name);
        for (const Triangle& f : r.mesh.faces)
          for (int c : f) ASSERT_TRUE(c >= 0 && c < r.mesh.num_vertices());
      } catch (const InputError&) {
      }
    }
  }
}

// ---- the real crowns --------------------------------------------------------------------------------------

TEST(MeshIoTeeth, RealCrownsLoadWithTheirDocumentedCounts) {
  const std::string dir = test::shared_teeth_dir();
  if (dir.empty()) GTEST_SKIP() << "../shared/teeth is absent: the real crowns are not available here";
  struct Expected {
    const char* file;
    int vertices, faces, loop_edges;
    const char* format;
  };
  for (const Expected& e : {Expected{"library-incisor-11.stl", 16105, 32000, 208, "stl-binary"},
                            Expected{"library-molar-16.stl", 24073, 47872, 272, "stl-binary"},
                            Expected{"technician-crown-1723719.ply", 11297, 21961, 631, "ply-binary"},
                            Expected{"scan-molar-26.ply", 5369, 10497, 239, "ply-binary"}}) {
    SCOPED_TRACE(e.file);
    const std::string path = dir + "/" + e.file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
    const ReadResult r = read_mesh(path);
    EXPECT_EQ(r.format, e.format);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    const MeshFacts f = compute_facts(r.mesh);
    EXPECT_EQ(f.num_vertices, e.vertices);
    EXPECT_EQ(f.num_faces, e.faces);
    ASSERT_EQ(f.boundary_loops.size(), 1u);
    EXPECT_EQ(f.boundary_loops[0].vertex_count, e.loop_edges);
    EXPECT_EQ(f.components, 1);
    EXPECT_TRUE(f.manifold);
    EXPECT_TRUE(f.orientation_consistent);
    EXPECT_GT(f.bbox_diagonal, 10.0);
    EXPECT_LT(f.bbox_diagonal, 25.0);
  }
}

}  // namespace
}  // namespace crownlink
