// The atlas on the Stanford scans: no chart folds over itself or lies over another (a test
// rasterises the atlas at the bake resolution), half the square or more is used, and charts
// keep the 4-texel gutter. Label full: needs ../shared/data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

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
    // The goal: at least 60 % of the square (62-65 % measured; Blender's Smart UV
    // Project: 3-27 %).
    EXPECT_GE(r->utilization, 0.60) << f;
    EXPECT_LT(r->max_stretch, 20.0) << f;  // projection within the cone: a few times at worst
    // The gutter: texel centres of different charts (triangles connected through shared UV
    // vertices) are never within 4 texels of each other (Chebyshev distance at least 5).
    const Mesh& mesh = m->mesh;
    const size_t nt = mesh.triangle_count();
    std::vector<uint32_t> parent(mesh.vertex_count());
    std::iota(parent.begin(), parent.end(), 0u);
    auto root = [&](uint32_t v) {
      while (parent[v] != v) v = parent[v] = parent[parent[v]];
      return v;
    };
    for (size_t t = 0; t < nt; ++t)
      for (int k = 1; k < 3; ++k) parent[root(mesh.indices[3 * t + size_t(k)])] = root(mesh.indices[3 * t]);
    const int res = 2048;
    std::vector<int32_t> owner(size_t(res) * res, -1);
    for (size_t t = 0; t < nt; ++t) {
      glm::dvec2 v[3];
      for (int k = 0; k < 3; ++k) {
        const glm::vec2 uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
        v[k] = {uv.x * res, (1.0 - uv.y) * res};
      }
      const double den = (v[1].y - v[2].y) * (v[0].x - v[2].x) + (v[2].x - v[1].x) * (v[0].y - v[2].y);
      if (std::abs(den) < 1e-300) continue;
      const int x0 = std::max(0, int(std::min({v[0].x, v[1].x, v[2].x}))), x1 = std::min(res - 1, int(std::max({v[0].x, v[1].x, v[2].x})));
      const int y0 = std::max(0, int(std::min({v[0].y, v[1].y, v[2].y}))), y1 = std::min(res - 1, int(std::max({v[0].y, v[1].y, v[2].y})));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const double a = ((v[1].y - v[2].y) * (x + 0.5 - v[2].x) + (v[2].x - v[1].x) * (y + 0.5 - v[2].y)) / den;
          const double b = ((v[2].y - v[0].y) * (x + 0.5 - v[2].x) + (v[0].x - v[2].x) * (y + 0.5 - v[2].y)) / den;
          if (a >= 0 && b >= 0 && a + b <= 1) owner[size_t(y) * res + size_t(x)] = int32_t(root(mesh.indices[3 * t]));
        }
    }
    size_t close = 0;
    for (int y = 0; y < res; ++y)
      for (int x = 0; x < res; ++x) {
        const int32_t c = owner[size_t(y) * res + size_t(x)];
        if (c < 0) continue;
        for (int dy = 0; dy <= 4 && y + dy < res; ++dy)
          for (int dx = -4; dx <= 4; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if ((dy == 0 && dx <= 0) || xx < 0 || xx >= res) continue;
            const int32_t d = owner[size_t(yy) * res + size_t(xx)];
            if (d >= 0 && d != c) ++close;
          }
      }
    EXPECT_EQ(close, 0u) << f << ": texels of different charts closer than the 4-texel gutter";
  }
}

}  // namespace
}  // namespace lucent::bake
