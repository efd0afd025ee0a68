// Printer export of the Stanford scans: the pre-flight's verdicts against the data README, and a
// watertight bunny exported in every format and read back. Label full: needs ../shared/data.
#include <gtest/gtest.h>

#include "core/repair.h"
#include "print/thicken.h"

#include "bake/baker.h"
#include "io/mesh_import.h"
#include "print/package.h"
#include "print/preflight.h"
#include "test_support.h"

namespace lucent::print {
namespace {

ExportInput baked(const std::filesystem::path& file, int res) {
  Result<ImportedMesh> m = import_mesh(file, {.flip_inward = true});
  EXPECT_TRUE(m.ok()) << m.error().message;
  bake::BakeOptions bo;
  bo.resolution = res;
  bo.samples = 4;
  Result<bake::BakeResult> b = bake::bake_ao(std::move(m->mesh), bo);
  EXPECT_TRUE(b.ok());
  ExportInput in;
  in.mesh = std::move(b->mesh);
  in.texture = b->ao;
  in.geometry_name = file.stem().string();
  in.texture_name = "ao";
  in.mesh_source = file.string();
  return in;
}

TEST(ExportShared, TheBunnyWithHolesIsRefusedAndTheWatertightOneExports) {
  LUCENT_NEED_DATA(data);
  test::TempDir dir;
  ExportOptions o;
  // stanford-bunny.obj: the data README's five holes in the base.
  Result<ExportResult> holes = export_package(baked(data / "meshes/bunny/stanford-bunny.obj", 512), o, dir.path());
  ASSERT_FALSE(holes.ok());
  EXPECT_NE(holes.error().message.find("in 5 holes"), std::string::npos) << holes.error().message;
  // bunny_watertight.obj at 100 mm: closed, outward; its thinnest places (ear rims) are about
  // 0.33 mm, so a 0.3 mm printer takes it.
  o.preflight.min_wall_mm = 0.3;
  const ExportInput in = baked(data / "meshes/bunny/bunny_watertight.obj", 512);
  Result<ExportResult> r = export_package(in, o, dir.path());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->preflight.printable());
  EXPECT_EQ(r->preflight.boundary_edges, 0u);
  EXPECT_GT(r->preflight.min_thickness_mm, 0.3);
  EXPECT_LT(r->preflight.min_thickness_mm, 0.5);
  Result<ThreeMfContent> c = read_3mf(r->folder / "bunny_watertight_ao.3mf");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->indices.size() / 3, r->preflight.triangles);
  Result<ImportedMesh> g = import_mesh(r->folder / "bunny_watertight_ao.glb");
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->mesh.triangle_count(), in.mesh.triangle_count());
  const glm::vec3 e = compute_bounds(g->mesh).extent();
  EXPECT_NEAR(std::max({e.x, e.y, e.z}), 100.0f, 1e-3f);
}

TEST(ExportShared, BuddhasPinchPointsAreNonManifoldOnceWelded) {
  LUCENT_NEED_DATA(data);
  test::TempDir dir;
  // The scan's 32 duplicated positions are pinch points joined by zero-area triangles; as the
  // printer sees the surface (positions welded) they are edges shared by four faces.
  Result<ExportResult> r = export_package(baked(data / "meshes/buddha/happy_buddha_54k.obj", 1024), {}, dir.path());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("non-manifold edges"), std::string::npos) << r.error().message;
}

TEST(RepairShared, TheStanfordBunnyAndTheBuddhaCloseAndTheBunnyPassesThePreflight) {
  LUCENT_NEED_DATA(data);
  auto repaired = [](const Mesh& m, RepairReport& r) {
    Result<Mesh> out = repair_mesh(m, {}, r);
    EXPECT_TRUE(out.ok()) << out.error().message;
    return out.ok() ? out.value() : Mesh{};
  };
  Result<ImportedMesh> bunny = import_mesh(data / "meshes/bunny/stanford-bunny.obj", {.generate_normals = false});
  ASSERT_TRUE(bunny.ok()) << bunny.error().message;
  RepairReport r;
  Mesh fixed = repaired(bunny->mesh, r);
  EXPECT_EQ(r.before.boundary_loops, 5u);  // the scan's five holes, two in the base
  EXPECT_EQ(r.holes_filled, 5u);
  EXPECT_TRUE(r.after.watertight());
  EXPECT_EQ(r.after.genus(), 0);
  EXPECT_GT(r.after.signed_volume, 0.0);
  // Not printable as the scan is (open); at 100 mm the scan also has a fold thinner than 0.5 mm:
  // pushed apart, the pre-flight passes.
  {
    Solid raw = weld(bunny->mesh);
    EXPECT_FALSE(preflight(raw, {}).printable());
  }
  const glm::vec3 e = compute_bounds(fixed).extent();
  const double mm = 100.0 / std::max({double(e.x), double(e.y), double(e.z)});
  Result<ThickenReport> t = thicken_thin_walls(fixed, mm, 0.5);
  ASSERT_TRUE(t.ok());
  EXPECT_GT(t->thin_before, 0u);
  EXPECT_EQ(t->thin_after, 0u);
  for (glm::vec3& p : fixed.positions) p *= float(mm);
  Solid solid = weld(fixed);
  const PreflightReport pre = preflight(solid, {});
  std::string problems;
  for (const std::string& p : pre.problems()) problems += p + "\n";
  EXPECT_TRUE(pre.printable()) << problems;

  // The Buddha: its 32 duplicated positions, once welded, pinch and open the surface; split and
  // closed again it is watertight, with no non-manifold edge.
  Result<ImportedMesh> buddha = import_mesh(data / "meshes/buddha/happy_buddha_54k.obj", {.generate_normals = false});
  ASSERT_TRUE(buddha.ok()) << buddha.error().message;
  RepairReport b;
  repaired(buddha->mesh, b);
  EXPECT_EQ(b.welded, 32u);
  EXPECT_GT(b.pinch_vertices_split, 0u);
  EXPECT_TRUE(b.after.watertight());
  EXPECT_EQ(b.after.nonmanifold_edges, 0u);
}

}  // namespace
}  // namespace lucent::print
