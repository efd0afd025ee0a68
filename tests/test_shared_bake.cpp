// The atlas on the Stanford scans: no chart folds over itself or lies over another (a test
// rasterises the atlas at the bake resolution). Label full: needs ../shared/data.
#include <gtest/gtest.h>

#include <cstdio>

#include "bake/atlas.h"
#include "io/mesh_import.h"
#include "test_support.h"

namespace lucent::bake {
namespace {

TEST(AtlasShared, StanfordMeshesGetValidUvs) {
  LUCENT_NEED_DATA(data);
  for (const char* f : {"bunny/stanford-bunny.obj", "dragon/dragon_100k_watertight.ply", "buddha/happy_buddha_54k.obj",
                        "armadillo/armadillo_50k.obj"}) {
    Result<ImportedMesh> m = import_mesh(data / "meshes" / f, {.flip_inward = true});
    ASSERT_TRUE(m.ok()) << m.error().message;
    Result<AtlasReport> r = make_atlas(m->mesh, {.resolution = 2048});
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::printf("%s: %d charts, %.1f %% of the texture, stretch mean %.2f\n", f, r->charts, 100 * r->utilization,
                r->mean_stretch);
    Status ok = check_uvs(m->mesh, 2048);  // no fold left, no chart over another
    EXPECT_TRUE(ok.ok()) << f << ": " << ok.error().message;
  }
}

}  // namespace
}  // namespace lucent::bake
