// Mesh model, cleaning and topology against hand-countable meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include <glm/geometric.hpp>

#include "core/default_scene.h"
#include "core/mesh.h"
#include "core/sha256.h"
#include "core/topology.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::make_cube;

TEST(Mesh, CubeVolumeAndBounds) {
  const Mesh cube = make_cube();
  EXPECT_NEAR(signed_volume(cube), 1.0, 1e-12);
  const Bounds b = compute_bounds(cube);
  EXPECT_EQ(b.lo, glm::vec3(0));
  EXPECT_EQ(b.hi, glm::vec3(1));
  EXPECT_NEAR(b.diagonal(), std::sqrt(3.0f), 1e-6f);
}

TEST(Mesh, FlipNegatesVolumeAndNormals) {
  Mesh cube = make_cube();
  compute_smooth_normals(cube);
  const glm::vec3 n0 = cube.normals[6];
  flip_winding(cube);
  EXPECT_NEAR(signed_volume(cube), -1.0, 1e-12);
  EXPECT_EQ(cube.normals[6], -n0);
}

TEST(Mesh, SmoothNormalsAreAreaWeightedAndUnit) {
  // Vertex 0 is shared by a triangle of area 2 facing +z and one of area 1/2 facing +y, both with
  // a right angle there, so angle weighting and a plain mean give (0, 1, 1) / sqrt 2 and area
  // weighting (0, 1/2, 2) / sqrt(17/4) = (0, 0.2425, 0.9701).
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, {1, 0, 0}};
  m.indices = {0, 1, 2, 0, 3, 4};
  compute_smooth_normals(m);
  const glm::vec3 want = glm::vec3(0.0f, 0.5f, 2.0f) / std::sqrt(4.25f);
  EXPECT_NEAR(glm::distance(m.normals[0], want), 0.0f, 1e-6f)
      << m.normals[0].x << " " << m.normals[0].y << " " << m.normals[0].z;
  // A vertex of one triangle only takes that triangle's normal; every normal is unit.
  EXPECT_NEAR(glm::distance(m.normals[1], glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(m.normals[3], glm::vec3(0, 1, 0)), 0.0f, 1e-6f);
  for (const glm::vec3& n : m.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
}

TEST(Sanitize, DropsDegenerateTrianglesAndUnusedVertices) {
  Mesh m = make_cube();
  m.positions.push_back({5, 5, 5});            // unused vertex 8
  m.positions.push_back({0.5f, 0.0f, 0.0f});   // vertex 9 on the edge 0-1
  m.indices.insert(m.indices.end(), {0, 0, 1});  // repeated index
  m.indices.insert(m.indices.end(), {0, 9, 1});  // collinear: zero area
  Result<SanitizeReport> r = sanitize_mesh(m, "cube.obj");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->degenerate_triangles, 2u);
  EXPECT_EQ(r->unused_vertices, 2u);  // 8, and 9 once its triangle is gone
  EXPECT_EQ(m.triangle_count(), 12u);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_NEAR(signed_volume(m), 1.0, 1e-12);
}

TEST(Sanitize, RefusesIndexOutOfRangeNamingTriangleAndVertex) {
  Mesh m = make_cube();
  m.indices[7] = 40211;
  Result<SanitizeReport> r = sanitize_mesh(m, "bunny.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().exit_code(), 2);
  EXPECT_NE(r.error().message.find("bunny.obj"), std::string::npos);
  EXPECT_NE(r.error().message.find("triangle 2"), std::string::npos);
  EXPECT_NE(r.error().message.find("40211"), std::string::npos);
  EXPECT_NE(r.error().message.find("has 8"), std::string::npos);
}

TEST(Sanitize, RefusesNonFiniteCoordinates) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    Mesh m = make_cube();
    m.positions[3].y = bad;
    Result<SanitizeReport> r = sanitize_mesh(m, "scan.ply");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("vertex 3"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("scan.ply"), std::string::npos);
  }
  Mesh m = make_cube();
  compute_smooth_normals(m);
  m.normals[2].x = std::numeric_limits<float>::quiet_NaN();
  Result<SanitizeReport> r = sanitize_mesh(m, "n.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("normal of vertex 2"), std::string::npos) << r.error().message;
}

TEST(Sanitize, RefusesNoTrianglesAndAllDegenerate) {
  Mesh empty;
  empty.positions = {{0, 0, 0}};
  Result<SanitizeReport> r = sanitize_mesh(empty, "empty.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no triangles"), std::string::npos);

  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.indices = {0, 1, 2};
  r = sanitize_mesh(flat, "flat.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("degenerate"), std::string::npos);
}

TEST(Sanitize, AZeroLengthNormalBecomesTheAreaWeightedMeanOfItsFacesNormals) {
  // The cube's corner (0,0,0) is shared by both triangles of its three faces at x, y and z = 0,
  // all of area 1/2: the replacement is -(1, 1, 1) / sqrt 3. The other normals stay as given.
  Mesh m = make_cube();
  m.normals.assign(m.positions.size(), glm::vec3(0, 0, 1));
  m.normals[0] = glm::vec3(0);
  Result<SanitizeReport> r = sanitize_mesh(m, "z.obj");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->zero_normals_replaced, 1u);
  EXPECT_NEAR(glm::distance(m.normals[0], glm::vec3(-1.0f) / std::sqrt(3.0f)), 0.0f, 1e-6f);
  for (size_t i = 1; i < m.normals.size(); ++i) EXPECT_EQ(m.normals[i], glm::vec3(0, 0, 1)) << i;
}

TEST(Sanitize, DegenerateThresholdScalesWithMesh) {
  // A millimetre-sized and a kilometre-sized cube are both kept whole.
  for (float scale : {1e-3f, 1e3f}) {
    Mesh m = make_cube();
    for (glm::vec3& p : m.positions) p *= scale;
    Result<SanitizeReport> r = sanitize_mesh(m, "s.obj");
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->degenerate_triangles, 0u) << scale;
  }
}

TEST(Topology, ClosedCube) {
  const Topology t = analyze_topology(make_cube());
  EXPECT_EQ(t.used_vertices, 8u);
  EXPECT_EQ(t.edges, 18u);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.nonmanifold_edges, 0u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.euler_characteristic, 2);
  ASSERT_TRUE(t.genus().has_value());
  EXPECT_EQ(*t.genus(), 0);
  EXPECT_TRUE(t.watertight());
  EXPECT_FALSE(t.inward());
}

TEST(Topology, OpenBoxHasOneHoleOfFourEdges) {
  Mesh m = make_cube();
  // Remove the top face (triangles 2 and 3).
  m.indices.erase(m.indices.begin() + 6, m.indices.begin() + 12);
  const Topology t = analyze_topology(m);
  EXPECT_EQ(t.boundary_edges, 4u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_FALSE(t.closed());
  EXPECT_FALSE(t.genus().has_value());
}

TEST(Topology, PinchedHolesCountTwice) {
  // Two triangles that share only vertex 0: one boundary walk would pass the pinch twice;
  // they are two holes (and two components).
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.indices = {0, 1, 2, 0, 3, 4};
  const Topology t = analyze_topology(m);
  EXPECT_EQ(t.boundary_edges, 6u);
  EXPECT_EQ(t.boundary_loops, 2u);
  EXPECT_EQ(t.components, 2u);
}

TEST(Topology, NonManifoldAndMisorientedEdges) {
  Mesh fin;  // three triangles on one edge
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fin.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  EXPECT_EQ(analyze_topology(fin).nonmanifold_edges, 1u);

  Mesh cube = make_cube();
  std::swap(cube.indices[1], cube.indices[2]);  // one triangle wound the other way
  const Topology t = analyze_topology(cube);
  EXPECT_EQ(t.misoriented_edges, 3u);
  EXPECT_FALSE(t.consistently_oriented());
  EXPECT_FALSE(t.genus().has_value());
}

TEST(Topology, InwardCubeIsReported) {
  Mesh cube = make_cube();
  flip_winding(cube);
  EXPECT_TRUE(analyze_topology(cube).inward());
}

TEST(Topology, WeldingJoinsSplitSeams) {
  // The cube with every face's vertices split (as glTF stores it): open unless welded.
  const Mesh cube = make_cube();
  Mesh split;
  for (uint32_t i : cube.indices) {
    split.indices.push_back(uint32_t(split.positions.size()));
    split.positions.push_back(cube.positions[i]);
  }
  EXPECT_EQ(analyze_topology(split).boundary_edges, 36u);
  const Topology welded = analyze_topology(split, {.weld_positions = true});
  EXPECT_EQ(welded.boundary_edges, 0u);
  EXPECT_EQ(welded.used_vertices, 8u);
  EXPECT_EQ(*welded.genus(), 0);
  EXPECT_EQ(welded.duplicate_positions, 36u - 8u);
}

TEST(Topology, TorusHasGenusOne) {
  // A 12 x 8 torus grid.
  Mesh m;
  const int nu = 12, nv = 8;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const float u = 6.2831853f * float(i) / nu, v = 6.2831853f * float(j) / nv;
      m.positions.push_back({(2 + std::cos(v)) * std::cos(u), std::sin(v), (2 + std::cos(v)) * std::sin(u)});
    }
  auto id = [&](int i, int j) { return uint32_t(((i + nu) % nu) * nv + (j + nv) % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.indices.insert(m.indices.end(), {id(i, j), id(i, j + 1), id(i + 1, j)});
      m.indices.insert(m.indices.end(), {id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  const Topology t = analyze_topology(m);
  EXPECT_EQ(t.euler_characteristic, 0);
  EXPECT_EQ(*t.genus(), 1);
  EXPECT_TRUE(t.watertight());
}

TEST(DefaultScene, WatertightOutwardGenusZero) {
  const Mesh m = make_default_scene();
  const Topology t = analyze_topology(m);
  EXPECT_TRUE(t.watertight());
  EXPECT_EQ(*t.genus(), 0);
  EXPECT_GT(t.signed_volume, 0.0);
  EXPECT_EQ(m.triangle_count(), 81920u);
  EXPECT_EQ(m.normals.size(), m.positions.size());
}

TEST(DefaultScene, DeterministicBitForBit) {
  const Mesh a = make_default_scene(), b = make_default_scene();
  ASSERT_EQ(a.positions.size(), b.positions.size());
  EXPECT_EQ(0, std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(glm::vec3)));
  EXPECT_EQ(a.indices, b.indices);
}

TEST(DefaultScene, HasThinFinsAndDeepCrevices) {
  // Fins reach out to ~1.1 while the body between them stays near 0.6: crevices about 0.5 deep
  // at the equator, and the fins are thin: beyond radius 0.9 lies under a fifth of the equator.
  const Mesh m = make_default_scene();
  float rmin = 1e9f, rmax = 0.0f;
  int outer = 0, ring = 0;
  for (const glm::vec3& p : m.positions) {
    const float r = glm::length(p);
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    if (std::abs(p.y) < 0.02f * r) {
      ++ring;
      if (r > 0.9f) ++outer;
    }
  }
  EXPECT_GT(rmax - rmin, 0.45f);
  ASSERT_GT(ring, 50);
  // On the equator r = 0.6 + 0.5 max(0, cos 6 phi)^6 (the bumps' factor sin 4y vanishes there and
  // stays under 0.08 in the ring), so r > 0.9 where cos 6 phi > 0.6^(1/6): a fraction
  // acos(0.6^(1/6)) / pi = 12.9 % of the circle. The ring's vertices sample it at ~800 points;
  // +-2 points for where they fall at the fins' edges.
  const double want = std::acos(std::pow(0.6, 1.0 / 6.0)) / M_PI;
  EXPECT_NEAR(double(outer) / ring, want, 0.02) << outer << " of " << ring;
}

// --- SHA-256 -------------------------------------------------------------------------------------

TEST(Sha256, KnownAnswersOfFips180) {
  // FIPS 180-2, appendix B: "abc", the 448-bit message, and the empty string (a common vector).
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // In pieces, and hex() twice: the same digest.
  Sha256 h;
  h.add("a").add("bc");
  EXPECT_EQ(h.hex(), sha256_hex("abc"));
  EXPECT_EQ(h.hex(), sha256_hex("abc"));
}

TEST(Sha256, FileEqualsTheTextsDigestAndAMissingFileIsNamed) {
  test::TempDir dir;
  // A million 'a' (FIPS 180-2, B.3), through the file reader's 64 KiB chunks.
  test::write_file(dir / "a.txt", std::string(1000000, 'a'));
  Result<std::string> h = sha256_file(dir / "a.txt");
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(*h, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  Result<std::string> missing = sha256_file(dir / "none.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("none.txt"), std::string::npos);
}

}  // namespace
}  // namespace lucent
