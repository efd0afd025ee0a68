#include <chrono>
#include <cstdio>
#include <iostream>

#include "app/cli.h"
#include "app/progress.h"
#include "bake/baker.h"
#include "study/stages.h"

namespace lucent::cli {


int run_bake(const Args& args) {
  auto out = args.value("out");
  if (!out) return report(Error::bad_input("--out DIR is required"));
  bake::BakeOptions o;
  // The defaults are BakeOptions' own (the help text prints the same).
  Result<long> res = args.integer("res", o.resolution, 16, 16384), samples = args.integer("samples", o.samples, 1, 1 << 20),
               seed = args.integer("seed", long(o.seed), 0, 1L << 62), dil = args.integer("dilate", o.dilation, 0, 1024),
               threads = args.integer("threads", o.threads, 0, 1024);
  for (auto* r : {&res, &samples, &seed, &dil, &threads})
    if (!*r) return report(r->error());
  Result<double> maxd = args.number("max-distance", o.max_distance, 0.0, 1e6);
  if (!maxd) return report(maxd.error());
  Result<double> adaptive = args.number("adaptive", o.adaptive_tolerance * 255.0, 0.0, 255.0);
  if (!adaptive) return report(adaptive.error());
  o.adaptive_tolerance = float(*adaptive / 255.0);
  Result<double> denoise = args.number("denoise", o.denoise, 0.0, 8.0);
  if (!denoise) return report(denoise.error());
  o.denoise = float(*denoise);
  o.resolution = int(*res);
  o.samples = int(*samples);
  o.seed = uint64_t(*seed);
  o.dilation = int(*dil);
  o.threads = int(*threads);
  o.max_distance = float(*maxd);
  o.ignore_backfaces = args.flag("ignore-backfaces");
  o.thickness = args.flag("thickness");
  if (const std::string sampling = args.text("ao-sampling"); sampling == "point") o.footprint = false;
  else if (sampling != "footprint")
    return report(Error::bad_input("--ao-sampling must be footprint or point, not '" + sampling + "'"));
  if (o.footprint && o.adaptive_tolerance > 0.0f)
    return report(Error::bad_input("--adaptive works on point samples only: add --ao-sampling point"));
  study::MeshSource mesh_source;
  if (!args.positional.empty()) mesh_source.mesh = args.positional[0];
  if (args.flag("repair")) {
    Result<RepairOptions> ro = repair_options(args);
    if (!ro) return report(ro.error());
    mesh_source.repair = *ro;
  }
  const std::string source = mesh_source.name();
  Result<study::LoadedMesh> mesh = study::load_mesh(mesh_source);
  if (!mesh) return report(mesh.error());
  for (const std::string& n : mesh->notes) std::cerr << "  note: " << n << "\n";
  ProgressBar bar;
  Result<bake::BakeResult> b =
      study::bake_stage(std::move(mesh->mesh), o, *out, source, {[&](const char* phase, double f) { bar(phase, f); }});
  if (!b) return report(b.error());
  std::printf("baked %s: %d charts, %.1f %% of the texture used, %zu texels x %.0f samples in %.2f s (%.1f Mrays/s) -> %s\n",
              source.c_str(), b->atlas.charts, 100 * b->atlas.utilization, b->texels,
              double(b->rays) / double(std::max<size_t>(1, b->texels)), b->seconds_ao,
              double(b->rays) / std::max(b->seconds_ao, 1e-9) / 1e6, out->c_str());
  return kOk;
}

}  // namespace lucent::cli
