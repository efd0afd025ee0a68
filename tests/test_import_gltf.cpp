// glTF import through tinygltf: primitives, modes, attribute encodings, node transforms, and
// every refusal with the file and element named.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include "core/topology.h"
#include "gltf_builder.h"
#include "io/mesh_import.h"
#include "import_support.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::GltfBuilder;
using test::TempDir;

const std::vector<float> kQuad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

TEST(GltfImport, IndexedTrianglesWithNormalsAndUvs) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  const int nrm = b.accessor(std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, 5126, "VEC3", 4);
  const int uv = b.accessor(std::vector<float>{0, 0, 1, 0, 1, 1, 0, 1}, 5126, "VEC2", 4);
  const int idx = b.indices_u16({0, 1, 2, 0, 2, 3});
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}}, idx)}})});
  b.write_gltf(dir / "quad.gltf");
  Result<ImportedMesh> r = import_mesh(dir / "quad.gltf");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangle_count(), 2u);
  EXPECT_EQ(r->mesh.vertex_count(), 4u);
  ASSERT_TRUE(r->mesh.has_uvs());
  EXPECT_EQ(r->mesh.uvs[2], glm::vec2(1, 0));  // glTF's v runs down the image; Lucent's up
  EXPECT_EQ(r->mesh.uvs[0], glm::vec2(0, 1));
  EXPECT_TRUE(r->report.normals_from_file);
  EXPECT_FALSE(r->report.normals_generated);
  EXPECT_EQ(r->mesh.normals[3], glm::vec3(0, 0, 1));
}

TEST(GltfImport, StripsAndFansTriangulate) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  // Strip 0 1 3 2 and fan 0 1 2 3 both cover the quad with two CCW triangles.
  const int strip = b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1, 3, 2}), 5);
  const int fan = b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1, 2, 3}), 6);
  b.scene({b.node({{"mesh", strip}}), b.node({{"mesh", fan}, {"translation", {0, 0, 1}}})});
  b.write_glb(dir / "modes.glb");
  Result<ImportedMesh> r = import_mesh(dir / "modes.glb");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->mesh.triangle_count(), 4u);
  EXPECT_EQ(r->mesh.submeshes.size(), 2u);
  // Every triangle faces +z (CCW seen from +z): strips alternate winding and must be corrected.
  for (size_t t = 0; t < 4; ++t) {
    const glm::vec3 a = r->mesh.positions[r->mesh.indices[3 * t]], bb = r->mesh.positions[r->mesh.indices[3 * t + 1]],
                    c = r->mesh.positions[r->mesh.indices[3 * t + 2]];
    EXPECT_GT(glm::cross(bb - a, c - a).z, 0.0f) << "triangle " << t;
  }
  // The fan's node is translated to z = 1.
  EXPECT_EQ(r->mesh.positions[r->mesh.indices[6]].z, 1.0f);
}

TEST(GltfImport, NodeTransformsCompose) {
  TempDir dir;
  GltfBuilder b;
  const int m = b.mesh({{"POSITION", b.positions(kQuad)}}, b.indices_u16({0, 1, 2, 0, 2, 3}));
  const int child = b.node({{"mesh", m}, {"scale", {2, 2, 2}}});
  // Parent: rotate 90 degrees about z (quaternion x y z w), then translate by (10, 0, 0).
  const float s = std::sqrt(0.5f);
  const int parent = b.node({{"children", {child}}, {"rotation", {0, 0, s, s}}, {"translation", {10, 0, 0}}});
  b.scene({parent});
  b.write_glb(dir / "nodes.glb");
  Result<ImportedMesh> r = import_mesh(dir / "nodes.glb");
  ASSERT_TRUE(r.ok()) << r.error().message;
  // Vertex (1, 0, 0) -> scale (2, 0, 0) -> rotate (0, 2, 0) -> translate (10, 2, 0).
  EXPECT_NEAR(glm::distance(r->mesh.positions[1], glm::vec3(10, 2, 0)), 0.0f, 1e-5f);
  // Normals were generated and follow the geometry (+z).
  ASSERT_TRUE(r->report.normals_generated);
  EXPECT_NEAR(r->mesh.normals[0].z, 1.0f, 1e-6f);
}

TEST(GltfImport, NormalizedIntegerAttributes) {
  TempDir dir;
  GltfBuilder b;
  // Quantized positions (KHR_mesh_quantization style: normalized signed shorts) and UVs as
  // normalized unsigned bytes.
  const int pos = b.accessor(std::vector<int16_t>{0, 0, 0, 0, 32767, 0, 0, 0, 32767, 32767, 0, 0, 0, 32767, 0, 0},
                             5122, "VEC3", 4, true);
  // Each VEC3 of shorts is 6 bytes; a 4-byte aligned stride would be 8: use an explicit stride.
  b.json()["bufferViews"][0]["byteStride"] = 8;
  const int uv = b.accessor(std::vector<uint8_t>{0, 0, 255, 0, 255, 255, 0, 255}, 5121, "VEC2", 4, true);
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}, {"TEXCOORD_0", uv}}, b.indices_u16({0, 1, 2, 0, 2, 3}))}})});
  b.write_glb(dir / "quant.glb");
  Result<ImportedMesh> r = import_mesh(dir / "quant.glb");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(glm::distance(r->mesh.positions[2], glm::vec3(1, 1, 0)), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(r->mesh.uvs[1], glm::vec2(1, 1)), 0.0f, 1e-6f);  // (1, 0) in glTF
}

TEST(GltfImport, PointsAndLinesAreSkippedWithACount) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  const int tris = b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1, 2, 0, 2, 3}));
  const int lines = b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1, 1, 2}), 1);
  b.scene({b.node({{"mesh", tris}}), b.node({{"mesh", lines}})});
  b.write_glb(dir / "mixed.glb");
  Result<ImportedMesh> r = import_mesh(dir / "mixed.glb");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->report.skipped_primitives, 1u);
  EXPECT_EQ(r->mesh.triangle_count(), 2u);
}

TEST(GltfImport, SeamSplitVerticesAreWeldedForTopology) {
  TempDir dir;
  GltfBuilder b;
  // Two triangles of a quad with their own vertices (split at the diagonal, as at a UV seam).
  const int pos = b.positions({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0});
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}})}})});
  b.write_glb(dir / "split.glb");
  Result<ImportedMesh> r = import_mesh(dir / "split.glb", {.analyze_file_topology = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->report.file_topology.has_value());
  EXPECT_EQ(r->report.file_topology->boundary_edges, 4u);  // the diagonal is shared once welded
  EXPECT_EQ(r->report.file_topology->boundary_loops, 1u);
}

const auto expect_refused = test::expect_import_refused;  // names the file and the element

TEST(GltfImport, RefusesSparseAccessors) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  b.json()["accessors"][pos]["sparse"] = {{"count", 1},
                                          {"indices", {{"bufferView", 0}, {"componentType", 5125}}},
                                          {"values", {{"bufferView", 0}}}};
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1, 2}))}})});
  b.write_glb(dir / "sparse.glb");
  expect_refused(dir / "sparse.glb", "accessor 0 (POSITION) is sparse");
}

TEST(GltfImport, RefusesMissingBufferFile) {
  TempDir dir;
  GltfBuilder b;
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", b.positions(kQuad)}}, b.indices_u16({0, 1, 2}))}})});
  b.write_gltf(dir / "lost.gltf");
  std::filesystem::remove(dir / "lost.bin");
  expect_refused(dir / "lost.gltf", "File not found : lost.bin");  // the buffer it refers to
}

TEST(GltfImport, RefusesIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  const int idx = b.indices_u32({0, 1, 40211});
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}}, idx)}})});
  b.write_glb(dir / "oob.glb");
  expect_refused(dir / "oob.glb", "accessor 1 (indices) refers to vertex 40211, but the primitive has 4");
}

TEST(GltfImport, RefusesAccessorPastItsBuffer) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  b.json()["accessors"][pos]["count"] = 400;
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}})}})});
  b.write_glb(dir / "short.glb");
  expect_refused(dir / "short.glb", "accessor 0 (POSITION) reads past the end of buffer 0");
}

TEST(GltfImport, RefusesTruncatedGlb) {
  TempDir dir;
  GltfBuilder b;
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", b.positions(kQuad)}}, b.indices_u16({0, 1, 2, 0, 2, 3}))}})});
  b.write_glb(dir / "whole.glb");
  const std::string bytes = test::read_file(dir / "whole.glb");
  test::write_file(dir / "cut.glb", bytes.substr(0, bytes.size() - 20));
  expect_refused(dir / "cut.glb", "truncated: the GLB header declares " + std::to_string(bytes.size()) +
                                      " bytes but the file has " + std::to_string(bytes.size() - 20));
  // Not a GLB at all, and another version of the format.
  test::write_file(dir / "text.glb", "{\"asset\": {\"version\": \"2.0\"}}");
  expect_refused(dir / "text.glb", "does not start with the magic 'glTF'");
  std::string v1 = bytes;
  v1[4] = 1;
  test::write_file(dir / "v1.glb", v1);
  expect_refused(dir / "v1.glb", "GLB version 1");
}

TEST(GltfImport, RefusesNaNPositions) {
  TempDir dir;
  GltfBuilder b;
  std::vector<float> q = kQuad;
  q[4] = std::numeric_limits<float>::quiet_NaN();
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", b.positions(q)}}, b.indices_u16({0, 1, 2}))}})});
  b.write_glb(dir / "nan.glb");
  expect_refused(dir / "nan.glb", "vertex 1 is not a finite number");
}

TEST(GltfImport, RefusesNoTriangles) {
  TempDir dir;
  GltfBuilder b;
  const int pos = b.positions(kQuad);
  b.scene({b.node({{"mesh", b.mesh({{"POSITION", pos}}, b.indices_u16({0, 1}), 1)}})});
  b.write_glb(dir / "lines.glb");
  expect_refused(dir / "lines.glb", "no triangles");
}

TEST(GltfImport, RefusesEmptyAndGarbageFiles) {
  TempDir dir;
  test::write_file(dir / "empty.glb", "");
  expect_refused(dir / "empty.glb", "empty");
  test::write_file(dir / "junk.gltf", "{ this is not json");
  expect_refused(dir / "junk.gltf", "parse error at line 1, column 4");
}

}  // namespace
}  // namespace lucent
