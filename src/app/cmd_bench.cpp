// `lucent bench`: accuracy and speed measured by the project itself. Ratios are taken within one
// run (the machine may be shared and noisy); frames alternate between the variants compared.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "render/gl.h"
#include "render/gl_context.h"
#include "render/gl_util.h"

namespace lucent::cli {

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

int bench_render(const Args& args) {
  Result<long> frames = args.integer("frames", 15, 1, 10000);
  if (!frames) return report(frames.error());
  Result<std::vector<StimulusSpec>> specs_r = stimuli_from_args(args);
  if (!specs_r) return report(specs_r.error());
  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());
  const GlContextInfo info = (*ctx)->info();
  std::printf("lucent bench render: %s (OpenGL %d.%d), %ld frames per variant, alternating\n", info.renderer.c_str(),
              info.major, info.minor, *frames);
  std::printf("%-34s %9s %10s %11s %9s %12s %9s\n", "mesh", "triangles", "opaque ms", "reversed ms", "rev/opq",
              "CPU twin ms", "GPU fps");

  nlohmann::json rows = nlohmann::json::array();
  StimulusRenderer renderer;
  for (StimulusSpec spec : *specs_r) {
    // Speed is about the shader: the default is the paper's 1920 x 1080.
    if (!args.value("width")) spec.width = 1920;
    if (!args.value("height")) spec.height = 1080;
    Result<LoadedStimulus> stim = load_stimulus_files(spec);
    if (!stim) return report(stim.error());
    const RenderSize size{spec.width, spec.height};
    Framebuffer fb(size.width, size.height, Framebuffer::Format::RGBA32F);
    if (Status s = fb.check(); !s) return report(s.error());

    StimulusScene scenes[2] = {stim->scene(), stim->scene()};
    scenes[0].material.mode = ward::Mode::Opaque;
    scenes[1].material.mode = ward::Mode::Reversed;
    std::vector<double> ms[2];
    for (long f = -2; f < *frames; ++f) {  // two warm-up rounds compile and upload
      for (int v = 0; v < 2; ++v) {
        fb.bind();
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        const auto t0 = Clock::now();
        if (Status s = renderer.draw(scenes[v], size); !s) return report(s.error());
        glFinish();
        if (f >= 0) ms[v].push_back(ms_since(t0));
      }
    }
    // The CPU twin shades the same pixels (from the GPU's G-buffer), reversed mode.
    Result<RenderOutput> g = renderer.render(scenes[1], size, true);
    if (!g) return report(g.error());
    std::vector<double> cpu;
    for (int i = 0; i < 3; ++i) {
      const auto t0 = Clock::now();
      const Image img = shade_gbuffer(*g, scenes[1]);
      cpu.push_back(ms_since(t0));
      if (img.empty()) return report(Error::runtime("CPU twin produced no image"));
    }
    const double mo = median(ms[0]), mr = median(ms[1]), mc = median(cpu);
    const std::string name = spec.mesh ? spec.mesh->filename().string() : "default scene";
    std::printf("%-34s %9zu %10.2f %11.2f %9.3f %12.1f %9.1f\n", name.c_str(), stim->mesh->triangle_count(), mo, mr,
                mr / mo, mc, 1000.0 / mr);
    rows.push_back({{"mesh", name}, {"triangles", stim->mesh->triangle_count()}, {"width", size.width},
                    {"height", size.height}, {"opaque_ms", mo}, {"reversed_ms", mr}, {"reversed_over_opaque", mr / mo},
                    {"cpu_twin_ms", mc}, {"gpu_fps", 1000.0 / mr}});
  }
  if (auto json = args.value("json")) {
    nlohmann::json j = {{"renderer", info.renderer}, {"gl_version", info.version}, {"frames", *frames}, {"rows", rows}};
    if (Status s = write_text_file(*json, j.dump(2) + "\n"); !s) return report(s.error());
    std::cout << "wrote " << *json << "\n";
  }
  return kOk;
}

}  // namespace

int run_bench(const Args& args) {
  if (args.positional.empty()) {
    std::cerr << "lucent bench: name a benchmark: render\n";
    return kBadUsage;
  }
  const std::string what = args.positional[0];
  Args rest = args;
  rest.positional.erase(rest.positional.begin());
  if (what == "render") return bench_render(rest);
  std::cerr << "lucent bench: unknown benchmark '" << what << "'; valid: render\n";
  return kBadUsage;
}

}  // namespace lucent::cli
