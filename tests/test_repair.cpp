// Mesh repair against hand-made defects with known answers: holes filled to the exact volume,
// duplicates and fins dropped, welding (exact and within a tolerance), pinch points split, the
// winding made consistent and outward, UVs kept per corner, thin walls pushed apart.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/geometric.hpp>

#include "core/repair.h"
#include "core/topology.h"
#include "io/mesh_import.h"
#include "io/mesh_write.h"
#include "print/preflight.h"
#include "print/thicken.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::make_cube;

Mesh repaired(const Mesh& m, RepairReport& r, RepairOptions o = {}) {
  Result<Mesh> out = repair_mesh(m, o, r);
  EXPECT_TRUE(out.ok()) << out.error().message;
  return out.ok() ? out.value() : Mesh{};
}

TEST(Repair, AHoleIsFilledToTheExactVolumeAndAWatertightMeshIsLeftAlone) {
  Mesh cube = make_cube();
  RepairReport same;
  const Mesh untouched = repaired(cube, same);
  EXPECT_FALSE(same.changed());
  EXPECT_EQ(untouched.triangle_count(), 12u);
  // The top face (z = 1) taken away: a square hole of 4 edges, filled with 2 triangles.
  Mesh open = cube;
  open.indices.erase(open.indices.begin() + 6, open.indices.begin() + 12);
  ASSERT_EQ(analyze_topology(open).boundary_loops, 1u);
  RepairReport r;
  const Mesh m = repaired(open, r);
  EXPECT_EQ(r.before.boundary_edges, 4u);
  EXPECT_EQ(r.holes_filled, 1u);
  EXPECT_EQ(r.hole_triangles_added, 2u);
  EXPECT_EQ(r.hole_vertices_added, 0u);
  EXPECT_TRUE(r.after.watertight());
  EXPECT_NEAR(signed_volume(m), 1.0, 1e-6);  // the fill is the square itself, wound outward
  // A hole larger than the limit is left, and said.
  RepairOptions small;
  small.max_hole_edges = 3;
  RepairReport left;
  repaired(open, left, small);
  EXPECT_EQ(left.holes_left, 1u);
  EXPECT_EQ(left.largest_hole_left, 4u);
  EXPECT_FALSE(left.after.closed());
  ASSERT_FALSE(left.notes.empty());
  EXPECT_NE(left.notes[0].find("raise --max-hole"), std::string::npos);
}

TEST(Repair, DuplicatesFinsUnweldedCopiesAndAFlippedFaceAreMended) {
  Mesh m = make_cube();
  // An unwelded copy of vertex 6 used by one face; the same face twice; a fin (one face and its
  // reverse on new vertices... here: on the cube's own corners); one face wound the wrong way.
  m.positions.push_back(m.positions[6]);
  const uint32_t copy = uint32_t(m.positions.size() - 1);
  m.indices[8] = copy;  // face 2 (4, 6, 7) uses the copy
  m.indices.insert(m.indices.end(), {0, 2, 1});  // face 0 again
  m.indices.insert(m.indices.end(), {0, 5, 2, 0, 2, 5});  // a fin across the cube, both ways
  std::swap(m.indices[12 + 1], m.indices[12 + 2]);       // face 4 wound the other way
  RepairReport r;
  const Mesh out = repaired(m, r);
  EXPECT_EQ(r.welded, 1u);
  EXPECT_EQ(r.duplicate_faces_removed, 1u);
  EXPECT_EQ(r.opposite_pairs_removed, 1u);
  EXPECT_EQ(r.faces_flipped, 1u);
  EXPECT_EQ(r.holes_filled, 0u);
  EXPECT_TRUE(r.after.watertight());
  EXPECT_EQ(out.triangle_count(), 12u);
  EXPECT_EQ(out.positions.size(), 8u);
  EXPECT_NEAR(signed_volume(out), 1.0, 1e-6);
}

TEST(Repair, AnInwardMeshIsTurnedOutwardAndNearVerticesWeldWithinTheTolerance) {
  Mesh m = make_cube();
  flip_winding(m);
  m.normals.clear();
  // Vertex 6's faces get a copy 1e-5 away: closed only once welded within the tolerance.
  m.positions.push_back(m.positions[6] + glm::vec3(1e-5f, 0, 0));
  const uint32_t copy = uint32_t(m.positions.size() - 1);
  for (size_t i = 0; i < 12; ++i)
    if (m.indices[i] == 6) m.indices[i] = copy;
  RepairReport exact;
  repaired(m, exact);
  EXPECT_EQ(exact.welded, 0u);  // not the same position: a crack, whose slits get filled as holes
  EXPECT_GT(exact.holes_filled, 0u);
  RepairOptions o;
  o.weld_tolerance = 1e-4;  // of the diagonal (1.73): 1.7e-4 > 1e-5
  RepairReport r;
  const Mesh out = repaired(m, r, o);
  EXPECT_EQ(r.welded, 1u);
  EXPECT_EQ(r.holes_filled, 0u);  // welded, nothing is open
  EXPECT_EQ(r.components_flipped, 1u);
  EXPECT_TRUE(r.after.watertight());
  EXPECT_NEAR(signed_volume(out), 1.0, 1e-4);
}

TEST(Repair, APinchPointIsSplitAndTheSheetsMoveApart) {
  // Two cubes meeting at one corner: (1, 1, 1) belongs to both.
  Mesh a = make_cube(), b = make_cube();
  for (glm::vec3& p : b.positions) p += glm::vec3(1.0f);
  Mesh m = a;
  const uint32_t base = uint32_t(m.positions.size());
  for (const glm::vec3& p : b.positions) m.positions.push_back(p);
  for (uint32_t i : b.indices) m.indices.push_back(base + i);
  RepairReport r;
  const Mesh out = repaired(m, r);
  EXPECT_EQ(r.welded, 1u);  // b's corner (0, 0, 0) + 1 is a's (1, 1, 1)
  EXPECT_EQ(r.pinch_vertices_split, 1u);
  EXPECT_EQ(r.after.nonmanifold_edges, 0u);
  EXPECT_EQ(r.after.components, 2u);
  EXPECT_TRUE(r.after.closed());
  // The two copies of the corner are apart now (2e-4 of the diagonal, into their own cubes).
  std::vector<glm::vec3> near;
  for (const glm::vec3& p : out.positions)
    if (glm::length(p - glm::vec3(1.0f)) < 0.01f) near.push_back(p);
  ASSERT_EQ(near.size(), 2u);
  EXPECT_NEAR(glm::length(near[0] - near[1]), 2 * 2e-4 * std::sqrt(12.0), 1e-5);
  // Left as it was when asked.
  RepairOptions keep;
  keep.split_pinches = false;
  RepairReport k;
  repaired(m, k, keep);
  EXPECT_EQ(k.pinch_vertices_split, 0u);
}

TEST(Repair, ABakedMeshKeepsItsUvsPerCornerAndTheFillTakesItsRims) {
  Mesh m = test::box(glm::vec3(0), glm::vec3(1));  // 4 vertices per face: split at every edge
  m.uvs.resize(m.positions.size());
  for (size_t i = 0; i < m.uvs.size(); ++i) m.uvs[i] = glm::vec2(float(i) / 24.0f, 0.5f);
  m.indices.erase(m.indices.begin(), m.indices.begin() + 6);  // the z = 1 face gone
  RepairOptions o;
  o.keep_uvs = true;
  RepairReport r;
  const Mesh out = repaired(m, r, o);
  EXPECT_EQ(r.holes_filled, 1u);
  EXPECT_TRUE(r.after.watertight());  // analysed on welded positions
  ASSERT_EQ(out.uvs.size(), out.positions.size());
  // Every corner's UV is one of the input's (the fill's borrowed from its rim).
  for (const glm::vec2& uv : out.uvs) {
    bool known = false;
    for (const glm::vec2& w : m.uvs) known |= uv == w;
    EXPECT_TRUE(known);
  }
  // The 20 remaining vertices keep theirs; the fill adds none.
  EXPECT_EQ(out.positions.size(), 20u);
}

TEST(Repair, ThinWallsArePushedApartAtThePrintSize) {
  // Two boxes 0.2 mm apart at a 100 mm print (the pair spans 10 units: 10 mm a unit) would print
  // as one; the walls facing each other move apart until 0.5 mm of air... here the "wall" is the
  // slab of one box 0.02 units = 0.2 mm thick.
  Mesh slab = test::box(glm::vec3(0, 0, 0), glm::vec3(10, 10, 0.02f));
  const Result<print::ThickenReport> t = print::thicken_thin_walls(slab, 10.0, 0.5);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_GT(t->thin_before, 0u);
  EXPECT_NEAR(t->thinnest_before_mm, 0.2, 1e-3);
  EXPECT_EQ(t->thin_after, 0u);
  EXPECT_GE(t->thinnest_after_mm, 0.5);
  const Bounds b = compute_bounds(slab);
  EXPECT_GE(double(b.extent().z) * 10.0, 0.5);   // the slab is now at least 0.5 mm thick
  EXPECT_LT(double(b.extent().z) * 10.0, 0.6);   // and not much more
}

TEST(Repair, BadInputIsRefusedNamingWhatIsWrong) {
  Mesh m = make_cube();
  m.positions[3].x = std::nanf("");
  RepairReport r;
  Result<Mesh> out = repair_mesh(m, {}, r);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.error().message.find("not finite"), std::string::npos);
  test::TempDir dir;
  Status s = write_mesh_file(dir / "fixed.stl", make_cube());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("fixed.stl"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "fixed.stl"));
  // OBJ and PLY read back as written.
  for (const char* name : {"c.obj", "c.ply"}) {
    ASSERT_TRUE(write_mesh_file(dir / name, make_cube()).ok());
    Result<ImportedMesh> back = import_mesh(dir / name, {.generate_normals = false});
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->mesh.triangle_count(), 12u);
    EXPECT_NEAR(signed_volume(back->mesh), 1.0, 1e-6);
  }
}

}  // namespace
}  // namespace lucent
