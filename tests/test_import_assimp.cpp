// OBJ, PLY and STL through Assimp: quirks that real scans have, and every refusal.
#include <gtest/gtest.h>

#include <cstring>

#include "io/mesh_import.h"
#include "import_support.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;
using test::write_file;

const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";

std::string crlf(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

const auto expect_refused = test::expect_import_refused;  // names the file and the element

// The mesh's area projected on z (positive when its triangles wind counter-clockwise seen from +z).
double signed_area_z(const Mesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const glm::vec3 p = m.positions[m.indices[3 * t]], q = m.positions[m.indices[3 * t + 1]], r = m.positions[m.indices[3 * t + 2]];
    a += 0.5 * double((q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x));
  }
  return a;
}

TEST(AssimpImport, ObjQuadsTriangulateToAClosedCube) {
  TempDir dir;
  write_file(dir / "cube.obj", kCubeObj);
  Result<ImportedMesh> r = import_mesh(dir / "cube.obj", {.analyze_file_topology = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.vertex_count(), 8u);
  EXPECT_EQ(r->mesh.triangle_count(), 12u);
  EXPECT_EQ(*r->report.vertices_in_file, 8u);
  EXPECT_EQ(*r->report.triangles_in_file, 12u);
  EXPECT_TRUE(r->report.file_topology->watertight());
  EXPECT_NEAR(signed_volume(r->mesh), 1.0, 1e-9);
  EXPECT_TRUE(r->report.normals_generated);
}

TEST(AssimpImport, ObjWithCrlfAndNonStandardLines) {
  // The armadillo_12k file has `begin` / `end` lines; the dragon and buddha files have CRLF.
  TempDir dir;
  write_file(dir / "odd.obj", crlf(std::string("begin\n# comment\n") + kCubeObj + "end\n"));
  Result<ImportedMesh> r = import_mesh(dir / "odd.obj");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangle_count(), 12u);
  EXPECT_EQ(r->mesh.vertex_count(), 8u);
}

TEST(AssimpImport, ObjUnusedVerticesAndDegenerateFacesAreCounted) {
  TempDir dir;
  write_file(dir / "extra.obj", std::string(kCubeObj) + "v 9 9 9\nv 8 8 8\nf 1 1 2\n");
  Result<ImportedMesh> r = import_mesh(dir / "extra.obj");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.vertex_count(), 8u);
  EXPECT_EQ(r->report.unused_dropped, 2u);
  EXPECT_EQ(r->report.degenerate_dropped, 1u);
  bool noted = false;
  for (const std::string& n : r->report.notes) noted |= n.find("2 vertices") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(ObjImport, CornersWithUvsAndNormalsGroupsAndNegativeIndices) {
  // Two triangles of a unit quad in group "top", written with v/vt/vn, v//vn and negative
  // corners; a line and a two-corner face are skipped; the shared diagonal corners have the same
  // position, UV and normal, so the quad has 4 vertices.
  TempDir dir;
  write_file(dir / "quad.obj",
             "mtllib missing.mtl\no quad\ng top\nusemtl paint\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
             "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
             "f 1/1/1 2/2/1 3/3/1\nf -4/-4/-1 -2/-2/-1 -1/-1/-1\nl 1 2\nf 1 2\n");
  Result<ImportedMesh> r = import_mesh(dir / "quad.obj");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangle_count(), 2u);
  EXPECT_EQ(r->mesh.vertex_count(), 4u);
  ASSERT_TRUE(r->mesh.has_uvs());
  ASSERT_TRUE(r->mesh.has_normals());
  EXPECT_TRUE(r->report.normals_from_file);
  for (size_t i = 0; i < r->mesh.vertex_count(); ++i) {
    EXPECT_EQ(r->mesh.uvs[i], glm::vec2(r->mesh.positions[i].x, r->mesh.positions[i].y)) << i;  // the UV is the position
    EXPECT_EQ(r->mesh.normals[i], glm::vec3(0, 0, 1)) << i;
  }
  EXPECT_EQ(r->report.skipped_primitives, 2u);
  ASSERT_EQ(r->mesh.submeshes.size(), 1u);
  EXPECT_EQ(r->mesh.submeshes[0].name, "top");
  EXPECT_NEAR(signed_area_z(r->mesh), 1.0, 1e-9);
  // A texture coordinate the file has not defined: refused with its line and corner.
  write_file(dir / "vt.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
  expect_refused(dir / "vt.obj", "line 5: face corner 2 '2/2' refers to a texture coordinate or normal that is not defined");
}

TEST(AssimpImport, InwardMeshIsFlippedOnRequest) {
  TempDir dir;
  // The cube with every face reversed.
  write_file(dir / "inward.obj",
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
             "f 2 3 4 1\nf 8 7 6 5\nf 5 6 2 1\nf 3 7 8 4\nf 4 8 5 1\nf 6 7 3 2\n");
  Result<ImportedMesh> keep = import_mesh(dir / "inward.obj");
  ASSERT_TRUE(keep.ok());
  EXPECT_LT(signed_volume(keep->mesh), 0.0);
  Result<ImportedMesh> flipped = import_mesh(dir / "inward.obj", {.flip_inward = true});
  ASSERT_TRUE(flipped.ok());
  EXPECT_TRUE(flipped->report.flipped);
  EXPECT_NEAR(signed_volume(flipped->mesh), 1.0, 1e-9);
}

TEST(AssimpImport, BinaryPlyWithExtraProperties) {
  // Like the dragon_100k file: binary little-endian, normals, and an int `flags` on vertices and
  // faces that a loader must skip.
  TempDir dir;
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty int flags\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty int flags\nend_header\n";
  std::string body;
  auto f32 = [&](float v) { body.append(reinterpret_cast<const char*>(&v), 4); };
  auto i32 = [&](int32_t v) { body.append(reinterpret_cast<const char*>(&v), 4); };
  const float p[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (const auto& v : p) {
    f32(v[0]); f32(v[1]); f32(v[2]);
    f32(0); f32(0); f32(1);
    i32(7);
  }
  body.push_back(char(3));
  i32(0); i32(1); i32(2);
  i32(99);
  write_file(dir / "tri.ply", header + body);
  Result<ImportedMesh> r = import_mesh(dir / "tri.ply");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->mesh.triangle_count(), 1u);
  EXPECT_TRUE(r->report.normals_from_file);
  EXPECT_EQ(r->mesh.normals[0], glm::vec3(0, 0, 1));
  EXPECT_EQ(r->mesh.positions[1], glm::vec3(1, 0, 0));

  // The same file cut inside the vertex data.
  write_file(dir / "cut.ply", header + body.substr(0, 30));
  expect_refused(dir / "cut.ply", "the header declares 3 vertices and 1 faces");
}

TEST(AssimpImport, AsciiAndBinaryStl) {
  TempDir dir;
  write_file(dir / "a.stl",
             "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
             "endsolid t\n");
  Result<ImportedMesh> a = import_mesh(dir / "a.stl");
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(a->mesh.triangle_count(), 1u);

  std::string bin(80, ' ');
  const uint32_t n = 2;
  bin.append(reinterpret_cast<const char*>(&n), 4);
  const float tris[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& t : tris) {
    bin.append(reinterpret_cast<const char*>(t), sizeof t);
    bin.append(2, '\0');
  }
  write_file(dir / "b.stl", bin);
  Result<ImportedMesh> b = import_mesh(dir / "b.stl");
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->mesh.triangle_count(), 2u);

  write_file(dir / "short.stl", bin.substr(0, 120));
  expect_refused(dir / "short.stl", "truncated: the binary STL header declares 2 triangles (184 bytes) but the file has 120");
}

TEST(AssimpImport, RefusesAPlyHeaderThatDeclaresMoreThanTheFileHolds) {
  // A 10^9-vertex header on a file of a few hundred bytes: refused before Assimp allocates for it.
  TempDir dir;
  for (const char* format : {"ascii", "binary_little_endian"}) {
    SCOPED_TRACE(format);
    write_file(dir / "huge.ply", std::string("ply\nformat ") + format +
                                     " 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\n"
                                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n");
    expect_refused(dir / "huge.ply", "the header declares 1000000000 vertices and 1 faces, more than the file's");
  }
}

TEST(AssimpImport, RefusesControlCharactersInsideAnAsciiPlyLine) {
  // Assimp ends a line at a carriage return and a word at a NUL, then aborts the process on the
  // short line (both found by the mesh fuzzer): refused first, naming the line.
  TempDir dir;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n";
  write_file(dir / "cr.ply", head + "1 \r0 0\n0 1 0\n3 0 1 2\n");
  expect_refused(dir / "cr.ply", "line 11 ('1 ?0 0'): a carriage return inside the line");
  write_file(dir / "nul.ply", head + "1 0 0\n0 1" + std::string(1, '\0') + " 0\n3 0 1 2\n");
  expect_refused(dir / "nul.ply", "line 12 ('0 1? 0'): a control character inside the line");
  write_file(dir / "crlf.ply", crlf(head + "1 0 0\n0 1 0\n3 0 1 2\n"));  // CRLF line ends are fine
  EXPECT_TRUE(import_mesh(dir / "crlf.ply").ok());
}

TEST(AssimpImport, RefusesObjIndexOutOfRange) {
  TempDir dir;
  write_file(dir / "oob.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  expect_refused(dir / "oob.obj", "line 4: face corner 3 refers to vertex 7, but only 3 vertices");
  write_file(dir / "neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n");
  expect_refused(dir / "neg.obj", "line 4: face corner 3 refers to vertex -4");
}

TEST(AssimpImport, RefusesNaNAndInfiniteCoordinates) {
  TempDir dir;
  write_file(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_refused(dir / "nan.obj", "not a finite number");
  write_file(dir / "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
  expect_refused(dir / "inf.obj", "not a finite number");
}

TEST(AssimpImport, RefusesEmptyFilesAndFilesWithoutTriangles) {
  TempDir dir;
  write_file(dir / "empty.obj", "");
  expect_refused(dir / "empty.obj", "empty");
  write_file(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_refused(dir / "points.obj", "no faces: the file defines 3 vertices and no face");
  write_file(dir / "empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\nend_header\n");
  expect_refused(dir / "empty.ply", "the header declares 0 vertices and 0 faces, so there is no surface");
}

TEST(MeshImport, RefusesMissingFilesFoldersAndUnknownFormats) {
  TempDir dir;
  expect_refused(dir / "nothing.obj", "no such file");
  expect_refused(dir.path(), "folder");
  write_file(dir / "mesh.xyz", "1 2 3\n");
  expect_refused(dir / "mesh.xyz", "unknown mesh format '.xyz'");
}

}  // namespace
}  // namespace lucent
