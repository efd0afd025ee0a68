// `lucent bench vertex`: the translucent mode's per-vertex quantities against their sample counts
// (issue 18's knobs: thickness 64 directions, AO 128): the error against an independent reference
// where there is one (a sphere's thickness is 4R/3 at every point: the cosine-weighted mean chord
// 2R cos t over the inward hemisphere) and a converged one otherwise, and the time of each, in one
// run, so the cost of each count is read beside what it buys.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <algorithm>
#include <vector>

#include <glm/geometric.hpp>

#include "app/cli.h"
#include "bake/ao_integrator.h"
#include "core/default_scene.h"
#include "io/mesh_import.h"
#include "raytrace/thickness.h"

namespace lucent::cli {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// RMS and largest difference of `x` from `ref`, over the vertices, divided by `scale`.
std::pair<double, double> errors(const std::vector<float>& x, const std::vector<float>& ref, double scale) {
  double ss = 0, mx = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double d = std::abs(double(x[i]) - double(ref[i])) / scale;
    ss += d * d;
    mx = std::max(mx, d);
  }
  return {std::sqrt(ss / double(std::max<size_t>(1, x.size()))), mx};
}

struct Named {
  std::string name;
  Mesh mesh;
  bool sphere = false;
  double radius = 0;
};

}  // namespace

int bench_vertex(const Args& args) {
  std::vector<Named> meshes;
  {
    Named s{"sphere (analytic thickness 4R/3)", {}, true, 1.0};
    // An icosphere of radius 1, 4 subdivisions (2562 vertices), unit normals.
    Mesh m = make_icosphere(1.0f, 4);
    s.mesh = std::move(m);
    meshes.push_back(std::move(s));
  }
  {
    Named d{"default scene (converged: 4096 directions)", make_default_scene(), false, 0};
    if (!d.mesh.has_normals()) compute_smooth_normals(d.mesh);
    meshes.push_back(std::move(d));
  }
  for (const std::string& f : args.positional) {
    Result<ImportedMesh> m = import_mesh(f, {.flip_inward = true});
    if (!m) return report(m.error());
    Named n{f + " (converged: 4096 directions)", std::move(m->mesh), false, 0};
    if (!n.mesh.has_normals()) compute_smooth_normals(n.mesh);
    meshes.push_back(std::move(n));
  }
  const std::vector<int> thickness_counts = {4, 16, 36, 64, 144, 256, 1024};
  const std::vector<int> ao_counts = {16, 32, 64, 128, 256, 512, 1024};
  for (const Named& n : meshes) {
    Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(n.mesh);
    if (!scene) return report(scene.error());
    std::printf("\n%s: %zu vertices\n", n.name.c_str(), n.mesh.positions.size());
    // Thickness, with the shader's two smoothing passes; the error relative to the mean.
    raytrace::ThicknessOptions to;
    std::vector<float> ref;
    if (n.sphere) {
      ref.assign(n.mesh.positions.size(), float(4.0 * n.radius / 3.0));
    } else {
      to.samples = 4096;
      ref = raytrace::vertex_thickness(**scene, n.mesh, to);
    }
    double mean = 0;
    for (float v : ref) mean += v;
    mean /= double(std::max<size_t>(1, ref.size()));
    std::printf("  thickness (2 smoothing passes): directions, RMS and largest error / mean thickness, seconds\n");
    for (int s : thickness_counts) {
      to.samples = s;
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<float> v = raytrace::vertex_thickness(**scene, n.mesh, to);
      const double secs = seconds_since(t0);
      const auto [rms, mx] = errors(v, ref, mean);
      std::printf("    %5d%s  %8.5f  %8.5f  %8.3f\n", s, s == 64 ? " (in use)" : "         ", rms, mx, secs);
      std::fflush(stdout);
    }
    // AO at the vertices, the shader's one smoothing pass; the error in AO units (0..1).
    if (n.sphere) continue;  // a convex body: AO is 1 everywhere at any count
    bake::AoOptions ao;
    ao.samples = 4096;
    Result<std::vector<float>> aref = bake::ambient_occlusion(**scene, n.mesh.positions, n.mesh.normals, ao);
    if (!aref) return report(aref.error());
    const std::vector<float> aref_s = raytrace::smooth_over_edges(n.mesh, *aref, 1);
    std::printf("  vertex AO (1 smoothing pass): directions, RMS and largest error (AO units), seconds\n");
    for (int s : ao_counts) {
      ao.samples = s;
      const auto t0 = std::chrono::steady_clock::now();
      Result<std::vector<float>> a = bake::ambient_occlusion(**scene, n.mesh.positions, n.mesh.normals, ao);
      if (!a) return report(a.error());
      const std::vector<float> v = raytrace::smooth_over_edges(n.mesh, *a, 1);
      const double secs = seconds_since(t0);
      const auto [rms, mx] = errors(v, aref_s, 1.0);
      std::printf("    %5d%s  %8.5f  %8.5f  %8.3f\n", s, s == 128 ? " (in use)" : "         ", rms, mx, secs);
      std::fflush(stdout);
    }
  }
  return kOk;
}

}  // namespace lucent::cli
