// Foundation timings: mesh import, topology and offscreen rendering of the default scene.
// Compare rows of one run only (the machine is shared): e.g. topology against import time.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/default_scene.h"
#include "core/topology.h"
#include "io/mesh_import.h"
#include "render/gl_context.h"
#include "render/lambert_renderer.h"

namespace {

using namespace lucent;

const Mesh& scene() {
  static const Mesh m = make_default_scene();
  return m;
}

// The default scene as an OBJ file in the temp folder, written once.
const std::filesystem::path& scene_obj() {
  static const std::filesystem::path p = [] {
    std::filesystem::path path = std::filesystem::temp_directory_path() / "lucent-bench-scene.obj";
    std::ofstream out(path);
    for (const glm::vec3& v : scene().positions) out << "v " << v.x << ' ' << v.y << ' ' << v.z << '\n';
    for (size_t t = 0; t < scene().indices.size(); t += 3)
      out << "f " << scene().indices[t] + 1 << ' ' << scene().indices[t + 1] + 1 << ' ' << scene().indices[t + 2] + 1 << '\n';
    return path;
  }();
  return p;
}

void BM_MakeDefaultScene(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(make_default_scene());
  state.SetItemsProcessed(state.iterations() * 81920);
}
BENCHMARK(BM_MakeDefaultScene)->Unit(benchmark::kMillisecond);

void BM_ImportObj(benchmark::State& state) {
  const auto& path = scene_obj();
  for (auto _ : state) {
    Result<ImportedMesh> r = import_mesh(path);
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * int64_t(scene().triangle_count()));
}
BENCHMARK(BM_ImportObj)->Unit(benchmark::kMillisecond);

void BM_Topology(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(analyze_topology(scene()));
  state.SetItemsProcessed(state.iterations() * int64_t(scene().triangle_count()));
}
BENCHMARK(BM_Topology)->Unit(benchmark::kMillisecond);

void BM_RenderLambertOffscreen(benchmark::State& state) {
  auto ctx = create_offscreen_context();
  if (!ctx) {
    state.SkipWithError(ctx.error().message.c_str());
    return;
  }
  const int w = int(state.range(0)), h = w * 3 / 4;
  const Camera cam = frame_bounds(compute_bounds(scene()), float(w) / float(h));
  for (auto _ : state) benchmark::DoNotOptimize(render_lambert(scene(), cam, {}, {w, h}));
  state.counters["pixels"] = double(w) * h;
}
BENCHMARK(BM_RenderLambertOffscreen)->Arg(320)->Arg(800)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
