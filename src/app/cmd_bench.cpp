// `lucent bench`: accuracy and speed measured by the project itself. Ratios are taken within one
// run (the machine may be shared and noisy); frames alternate between the variants compared.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "bake/ao_integrator.h"
#include "bake/atlas.h"
#include "bake/texels.h"
#include "study/stimulus_set.h"
#include "core/default_scene.h"
#include "io/mesh_import.h"
#include "app/scene_input.h"
#include "app/textures_run.h"
#include "bake/baker.h"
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
  Result<long> frames = args.integer("frames", BenchDefaults::render_frames, 1, 10000);
  if (!frames) return report(frames.error());
  Result<std::vector<StimulusSpec>> specs_r = stimuli_from_args(args);
  if (!specs_r) return report(specs_r.error());
  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());
  const GlContextInfo info = (*ctx)->info();
  std::printf("lucent bench render: %s (OpenGL %d.%d), %ld frames per variant, alternating\n", info.renderer.c_str(),
              info.major, info.minor, *frames);
  // The variants, alternating frame by frame so that their ratios are fair on a busy machine:
  // the paper's two modes, then the translucent mode and what each of its effects costs.
  struct Variant {
    const char* name;
    ward::Mode mode;
    bool shadows;
  };
  const Variant variants[] = {{"opaque", ward::Mode::Opaque, false},
                              {"reversed", ward::Mode::Reversed, false},
                              {"opaque+shadows", ward::Mode::Opaque, true},
                              {"translucent", ward::Mode::Translucent, true}};
  constexpr int kVariants = 4;
  std::printf("%-24s %9s", "mesh", "triangles");
  for (const Variant& v : variants) std::printf(" %15s", (std::string(v.name) + " ms").c_str());
  std::printf(" %9s %9s %12s %9s\n", "rev/opq", "trl/rev", "CPU twin ms", "GPU fps");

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

    // One stimulus per variant: a scene points into its stimulus (thickness, occlusion).
    std::vector<LoadedStimulus> moded(kVariants, *stim);
    std::vector<StimulusScene> scenes;
    for (int v = 0; v < kVariants; ++v) {
      moded[size_t(v)].spec.material.mode = variants[v].mode;
      moded[size_t(v)].spec.shadows = variants[v].shadows;
      scenes.push_back(moded[size_t(v)].scene());
    }
    std::vector<double> ms[kVariants];
    for (long f = -2; f < *frames; ++f) {  // two warm-up rounds compile and upload
      for (int v = 0; v < kVariants; ++v) {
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
    const double mo = median(ms[0]), mr = median(ms[1]), mt = median(ms[3]), mc = median(cpu);
    const std::string name = spec.mesh ? spec.mesh->filename().string() : "default scene";
    std::printf("%-24s %9zu", name.c_str(), stim->mesh->triangle_count());
    for (int v = 0; v < kVariants; ++v) std::printf(" %15.2f", median(ms[v]));
    std::printf(" %9.3f %9.3f %12.1f %9.1f\n", mr / mo, mt / mr, mc, 1000.0 / mr);
    nlohmann::json row = {{"mesh", name}, {"triangles", stim->mesh->triangle_count()}, {"width", size.width},
                          {"height", size.height}, {"lighting", preset_name(spec.lighting)}, {"opaque_ms", mo},
                          {"reversed_ms", mr}, {"reversed_over_opaque", mr / mo}, {"translucent_over_reversed", mt / mr},
                          {"cpu_twin_ms", mc}, {"gpu_fps", 1000.0 / mr}};
    for (int v = 0; v < kVariants; ++v) row["ms"][variants[v].name] = median(ms[v]);
    rows.push_back(row);
  }
  if (auto json = args.value("json")) {
    nlohmann::json j = {{"renderer", info.renderer}, {"gl_version", info.version}, {"frames", *frames}, {"rows", rows}};
    if (Status s = write_text_file(*json, j.dump(2) + "\n"); !s) return report(s.error());
    std::cout << "wrote " << *json << "\n";
  }
  return kOk;
}

// AO accuracy against time: RMSE against a converged reference on a fixed subset of texels,
// seconds and rays/s of the whole bake per sample count, and Embree's raw occlusion throughput on
// the same mesh and threads in the same run.
int bench_ao(const Args& args) {
  Result<long> res = args.integer("res", 16, 8192), ref = args.integer("reference-samples", 64, 1 << 20),
               top = args.integer("max-samples", 16, 1 << 20);
  for (auto* r : {&res, &ref, &top})
    if (!*r) return report(r->error());
  std::vector<std::string> files = args.positional;
  if (files.empty()) files.push_back("");
  std::printf("lucent bench ao: %ld x %ld texels, reference %ld samples on a fixed subset of 2000 texels\n", *res, *res,
              *ref);
  nlohmann::json out = nlohmann::json::array();
  for (const std::string& f : files) {
    Result<Mesh> loaded = mesh_or_default_scene(f);
    if (!loaded) return report(loaded.error());
    Mesh mesh = std::move(loaded).value();
    Result<bake::AtlasReport> atlas = bake::make_atlas(mesh, {.resolution = int(*res)});
    if (!atlas) return report(atlas.error());
    bake::TexelSet ts = bake::rasterize_texels(mesh, int(*res));
    bake::add_footprints(mesh, ts);
    Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(mesh);
    if (!scene) return report(scene.error());
    const size_t stride = std::max<size_t>(1, ts.texel.size() / 2000);
    std::vector<glm::vec3> sp, sn;
    std::vector<size_t> subset;
    for (size_t i = 0; i < ts.texel.size(); i += stride) {
      sp.push_back(ts.position[i]);
      sn.push_back(ts.normal[i]);
      subset.push_back(i);
    }
    // The reference integrates Eq. 1 over each texel's footprint (what a printer resampling the
    // texture averages), as the default bake does; the point-sampled bake is measured against it too.
    bake::AoOptions footprint{.samples = int(*ref), .seed = 777};
    footprint.footprint_mesh = &mesh;
    footprint.footprint = &ts;
    footprint.footprint_index = &subset;
    Result<std::vector<float>> reference = bake::ambient_occlusion(**scene, sp, sn, footprint);
    footprint.footprint_index = nullptr;
    if (!reference) return report(reference.error());
    const std::string name = f.empty() ? "default scene" : std::filesystem::path(f).filename().string();
    Result<double> sigma_arg = args.number("denoise", 0.0, 8.0);
    if (!sigma_arg) return report(sigma_arg.error());
    const float sigma = float(*sigma_arg);
    std::printf("\n%s: %zu texels, %d charts (%.0f %% used); footprint-integrated bake, and the point-sampled one's RMSE\n"
                "%8s %10s %10s %12s %10s %10s %12s %10s %10s\n", name.c_str(), ts.texel.size(),
                atlas->charts, 100 * atlas->utilization, "samples", "RMSE", "seconds", "Mrays/s", "vs raw", "vs raw256", "denoised",
                "point", "point s");
    const double raw = bake::raw_occlusion_rays_per_second(**scene, ts.position, ts.normal,
                                                           std::min<size_t>(ts.texel.size() * 256, 20000000), 0);
    // RMSE of a bake against the reference, over the reference's texels.
    auto rmse_of = [&](const std::vector<float>& ao) {
      double se = 0;
      for (size_t k = 0, i = 0; i < ts.texel.size(); i += stride, ++k) {
        const double d = double(ao[i]) - double((*reference)[k]);
        se += d * d;
      }
      return std::sqrt(se / double(sp.size()));
    };
    // Where the error first falls to 1/255: between that row and the one before, the error is a
    // power of the sample count; the count where it crosses, and the time at that row's speed.
    struct Crossing {
      double samples = -1, seconds = 0, prev_rmse = 0;
      void row(long n, double rmse, double sec) {
        if (samples < 0 && rmse <= 1.0 / 255.0) {
          samples = double(n);
          seconds = sec;
          if (n > 16 && prev_rmse > rmse && rmse > 0) {
            const double frac = std::log(prev_rmse * 255.0) / std::log(prev_rmse / rmse);
            samples = double(n / 2) * std::pow(2.0, std::clamp(frac, 0.0, 1.0));
            seconds = sec * samples / double(n);
          }
        }
        prev_rmse = rmse;
      }
    } plain, smooth;
    for (long n = 16; n <= *top; n *= 2) {
      auto t0 = Clock::now();
      Result<std::vector<float>> point_ao = bake::ambient_occlusion(**scene, ts.position, ts.normal, {.samples = int(n), .seed = 1});
      const double point_sec = ms_since(t0) / 1000.0;
      if (!point_ao) return report(point_ao.error());
      const double point_rmse = rmse_of(*point_ao);
      bake::AoOptions fo = footprint;
      fo.samples = int(n);
      fo.seed = 1;
      size_t cast = 0;
      fo.rays_cast = &cast;
      t0 = Clock::now();
      Result<std::vector<float>> ao = bake::ambient_occlusion(**scene, ts.position, ts.normal, fo);
      const double sec = ms_since(t0) / 1000.0;
      if (!ao) return report(ao.error());
      const double rmse = rmse_of(*ao);
      const auto t1 = Clock::now();
      const std::vector<float> denoised = bake::denoise(ts, *ao, sigma, int(n));
      const double denoise_sec = ms_since(t1) / 1000.0;
      const double rmse_denoised = rmse_of(denoised);
      const double rps = double(cast) / std::max(sec, 1e-9);
      // Embree alone on the same work: as many rays per texel as this row (up to 256), in surface order.
      const double raw_row = n >= 256 ? raw
                                      : bake::raw_occlusion_rays_per_second(**scene, ts.position, ts.normal,
                                                                            std::min<size_t>(ts.texel.size() * size_t(n), 20000000), 0, int(n));
      std::printf("%8ld %10.5f %10.3f %12.1f %10.2f %10.2f %12.5f %10.5f %10.3f\n", n, rmse, sec, rps / 1e6, rps / raw_row,
                  rps / raw, rmse_denoised, point_rmse, point_sec);
      plain.row(n, rmse, sec);
      smooth.row(n, rmse_denoised, sec + denoise_sec);
      out.push_back({{"mesh", name}, {"samples", n}, {"rmse", rmse}, {"seconds", sec}, {"rays_per_second", rps},
                     {"raw_rays_per_second", raw_row}, {"efficiency", rps / raw_row},
                     {"raw_256_rays_per_second", raw}, {"efficiency_vs_256", rps / raw}, {"denoise_sigma", sigma},
                     {"rmse_denoised", rmse_denoised}, {"seconds_denoise", denoise_sec}, {"ao_sampling", "footprint"},
                     {"point_rmse", point_rmse}, {"point_seconds", point_sec}});
    }
    std::printf("raw Embree occlusion, 256 rays per texel: %.1f Mrays/s (vs raw: against Embree alone with the row's rays per texel)\n", raw / 1e6);
    for (auto [label, c] : {std::pair{"", &plain}, std::pair{"denoised ", &smooth}}) {
      if (c->samples < 0) {
        std::printf("%sRMSE 1/255 not reached\n", label);
        continue;
      }
      std::printf("%sRMSE 1/255 at %.0f samples (interpolated), %.2f s, %.1f us per texel\n", label, c->samples,
                  c->seconds, 1e6 * c->seconds / double(ts.texel.size()));
      out.push_back({{"mesh", name}, {std::string(label).empty() ? "reaches_1_255" : "denoised_reaches_1_255",
                                      {{"samples", c->samples}, {"seconds", c->seconds}, {"texels", ts.texel.size()},
                                       {"us_per_texel", 1e6 * c->seconds / double(ts.texel.size())}}}});
    }
    // Packets sorted by direction against the sequence order, the same rays: twice each,
    // alternating, the faster of each pair.
    {
      const int n = int(std::min<long>(*top, 256));
      double sorted_s = 1e30, ordered_s = 1e30;
      for (int rep = 0; rep < 2; ++rep)
        for (bool sorted : {true, false}) {
          const auto t0 = Clock::now();
          bake::AoOptions so = footprint;
          so.samples = n;
          so.seed = 1;
          so.sort_directions = sorted;
          Result<std::vector<float>> ao = bake::ambient_occlusion(**scene, ts.position, ts.normal, so);
          if (!ao) return report(ao.error());
          double& best = sorted ? sorted_s : ordered_s;
          best = std::min(best, ms_since(t0) / 1000.0);
        }
      std::printf("packets sorted by direction: %.3f s, in sequence order: %.3f s at %d samples (%.2fx)\n", sorted_s,
                  ordered_s, n, ordered_s / sorted_s);
      out.push_back({{"mesh", name}, {"sorted_packets", {{"samples", n}, {"seconds_sorted", sorted_s},
                                                         {"seconds_in_order", ordered_s}}}});
    }
    // Adaptive sampling: each texel stops at the first doubling (from 128) that moves it by half a
    // gray level or less; the cap is the column's sample count.
    Result<double> tol_arg = args.number("adaptive", 0.0, 255.0);
    if (!tol_arg) return report(tol_arg.error());
    const float tol = float(*tol_arg / 255.0);
    std::printf("adaptive, point-sampled (tolerance %.2f/255):\n%8s %10s %10s %10s %12s\n", double(tol) * 255, "cap", "mean spp", "RMSE",
                "seconds", "Mrays/s");
    long areach = -1;
    double areach_s = 0;
    for (long n = 256; n <= *top; n *= 2) {
      size_t cast = 0;
      const auto t0 = Clock::now();
      Result<std::vector<float>> ao = bake::ambient_occlusion(
          **scene, ts.position, ts.normal, {.samples = int(n), .seed = 1, .adaptive_tolerance = tol, .rays_cast = &cast});
      const double sec = ms_since(t0) / 1000.0;
      if (!ao) return report(ao.error());
      const double rmse = rmse_of(*ao);
      const double mean = double(cast) / double(ts.texel.size());
      std::printf("%8ld %10.1f %10.5f %10.3f %12.1f\n", n, mean, rmse, sec, double(cast) / std::max(sec, 1e-9) / 1e6);
      if (areach < 0 && rmse <= 1.0 / 255.0) {
        areach = n;
        areach_s = sec;
      }
      out.push_back({{"mesh", name}, {"adaptive_tolerance", tol}, {"cap", n}, {"mean_samples", mean}, {"rmse", rmse},
                     {"seconds", sec}, {"rays_per_second", double(cast) / std::max(sec, 1e-9)}});
    }
    std::printf("adaptive: RMSE 1/255 %s\n",
                areach > 0 ? ("reached with a cap of " + std::to_string(areach) + " in " + std::to_string(areach_s) + " s").c_str()
                           : "not reached");
  }
  if (auto json = args.value("json")) {
    if (Status s = write_text_file(*json, out.dump(2) + "\n"); !s) return report(s.error());
  }
  return kOk;
}

// Texture selection accuracy against time: the irradiance pass's samples per pixel against the
// error of both scores (against a reference with many more samples) and whether the choice
// changes; the factorised direct-light render against full renders with 1-3 bounces; the time
// per candidate after the irradiance pass.
int bench_textures(const Args& args) {
  Result<long> ref = args.integer("reference-spp", BenchDefaults::textures_reference_spp, 16, 1 << 16), bw = args.integer("bounce-width", 32, 2048);
  if (!ref) return report(ref.error());
  if (!bw) return report(bw.error());
  Args setup_args;  // lucent textures' defaults, with this run's environment
  setup_args.options_ = &command("textures").options;
  if (auto env = args.value("environment")) setup_args.values_["env"] = *env;
  Result<TextureSetup> setup = texture_setup_from_args(setup_args);
  if (!setup) return report(setup.error());
  std::vector<std::string> files = args.positional;
  if (files.empty()) files.push_back("");
  std::printf("lucent bench textures: 28 candidates, 512 x 512 renders, environment %s; reference %ld spp\n",
              setup->info.env_source.c_str(), *ref);
  nlohmann::json out = nlohmann::json::array();
  for (const std::string& f : files) {
    Result<Mesh> loaded = mesh_or_default_scene(f);
    if (!loaded) return report(loaded.error());
    Mesh mesh = std::move(loaded).value();
    const std::string name = f.empty() ? "default scene" : std::filesystem::path(f).filename().string();
    bake::BakeOptions bo;
    bo.resolution = 512;
    bo.samples = 64;
    Result<bake::BakeResult> b = bake::bake_ao(std::move(mesh), bo);
    if (!b) return report(b.error());
    Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(b->mesh);
    if (!scene) return report(scene.error());
    auto run = [&](textures::SelectionOptions o) { return textures::select_textures(**scene, b->mesh, b->ao, name, setup->env, o); };
    textures::SelectionOptions base = setup->options;
    base.keep_renders = false;
    textures::SelectionOptions ro = base;
    ro.render.spp = int(*ref);
    ro.render.seed = 12345;  // independent of the rows' seed
    Result<textures::SelectionResult> reference = run(ro);
    if (!reference) return report(reference.error());
    auto compare = [](const textures::SelectionResult& a, const textures::SelectionResult& r, double& dc, double& ds) {
      dc = ds = 0;
      for (size_t i = 0; i < a.candidates.size(); ++i) {
        dc = std::max(dc, std::abs(a.candidates[i].score - r.candidates[i].score));
        ds = std::max(ds, std::abs(a.candidates[i].pattern_index - r.candidates[i].pattern_index));
      }
    };
    const auto& rt1 = reference->candidates[reference->texture1].params;
    const auto& rt2 = reference->candidates[reference->texture2].params;
    std::printf("\n%s (%zu triangles, %zu object pixels): reference texture 1 t %g g %g, texture 2 t %g g %g\n",
                name.c_str(), b->mesh.triangle_count(), reference->object_pixels, rt1.threshold, rt1.gamma,
                rt2.threshold, rt2.gamma);
    std::printf("%6s %12s %12s %9s %9s %12s %14s %12s\n", "spp", "max |dC|", "max |dSPI|", "tex1 ok", "tex2 ok",
                "irradiance s", "candidates s", "ms/candidate");
    for (int spp : {4, 8, 16, 32, 64, 128, 256}) {
      textures::SelectionOptions o = base;
      o.render.spp = spp;
      Result<textures::SelectionResult> r = run(o);
      if (!r) return report(r.error());
      double dc, ds;
      compare(*r, *reference, dc, ds);
      const bool ok1 = r->texture1 == reference->texture1, ok2 = r->texture2 == reference->texture2;
      const double per = 1000 * r->seconds_candidates / double(r->candidates.size());
      std::printf("%6d %12.5f %12.5f %9s %9s %12.2f %14.3f %12.2f\n", spp, dc, ds, ok1 ? "same" : "CHANGED",
                  ok2 ? "same" : "CHANGED", r->seconds_frame, r->seconds_candidates, per);
      out.push_back({{"mesh", name}, {"table", "spp"}, {"spp", spp}, {"max_abs_contrast_error", dc},
                     {"max_abs_pattern_index_error", ds}, {"texture1_same", ok1}, {"texture2_same", ok2},
                     {"seconds_irradiance", r->seconds_frame}, {"seconds_candidates", r->seconds_candidates},
                     {"ms_per_candidate", per}});
    }
    // Choices the paper leaves open, at a stimulus set's bake and selection (study::SetSpec's
    // defaults): Eq. 2's gray levels from sRGB-encoded AO (the default) or linear AO, the bake with
    // its denoiser (the default) or without, and the view transform (Standard, the default, or
    // Blender's Filmic). Does texture 1 or 2 change?
    {
      const study::SetSpec set_defaults;
      std::printf("choices at a stimulus set's bake (%d^2, %d samples) and selection (%d px, %d spp):\n%10s %8s %10s %16s %16s\n",
                  set_defaults.bake_resolution, set_defaults.bake_samples, set_defaults.selection_size,
                  set_defaults.selection_spp, "denoiser", "encoding", "view", "texture 1", "texture 2");
      Result<textures::ViewTransform> filmic = textures::make_view_transform("filmic");
      std::string default1, default2;
      for (bool denoised : {true, false}) {
        Result<Mesh> again = mesh_or_default_scene(f);
        if (!again) return report(again.error());
        bake::BakeOptions so;
        so.resolution = set_defaults.bake_resolution;
        so.samples = set_defaults.bake_samples;
        so.denoise = denoised ? bake::BakeOptions{}.denoise : 0.0f;  // lucent bake's denoiser, or none
        Result<bake::BakeResult> sb = bake::bake_ao(std::move(again).value(), so);
        if (!sb) return report(sb.error());
        Result<std::unique_ptr<raytrace::RayScene>> ss = raytrace::RayScene::build(sb->mesh);
        if (!ss) return report(ss.error());
        struct Variant {
          textures::AoEncoding encoding;
          bool filmic;
        };
        std::vector<Variant> variants = {{textures::AoEncoding::Srgb, false}, {textures::AoEncoding::Linear, false}};
        if (denoised && filmic) variants.push_back({textures::AoEncoding::Srgb, true});
        for (const Variant& v : variants) {
          textures::SelectionOptions o = base;
          o.render.width = o.render.height = set_defaults.selection_size;
          o.render.spp = set_defaults.selection_spp;
          o.ao_encoding = v.encoding;
          if (v.filmic) o.view = *filmic;
          Result<textures::SelectionResult> r = textures::select_textures(**ss, sb->mesh, sb->ao, name, setup->env, o);
          if (!r) return report(r.error());
          const std::string n1 = textures::candidate_label(r->candidates[r->texture1]),
                            n2 = textures::candidate_label(r->candidates[r->texture2]);
          if (default1.empty()) default1 = n1, default2 = n2;
          std::printf("%10s %8s %10s %11s %4s %11s %4s\n", denoised ? "on" : "off", textures::ao_encoding_name(v.encoding),
                      o.view.name.c_str(), n1.c_str(), n1 == default1 ? "" : "(!)", n2.c_str(), n2 == default2 ? "" : "(!)");
          out.push_back({{"mesh", name}, {"table", "choices"}, {"denoiser", denoised}, {"ao_encoding", textures::ao_encoding_name(v.encoding)},
                         {"view_transform", o.view.name}, {"texture1", n1}, {"texture2", n2},
                         {"texture1_as_default", n1 == default1}, {"texture2_as_default", n2 == default2}});
        }
      }
      if (!filmic) std::printf("(no Filmic row: %s)\n", filmic.error().message.c_str());
      std::printf("(!): differs from the default (denoiser on, srgb, standard)\n");
    }
    // Interreflections: the factorised render against full path tracing, at a smaller size (the
    // filter bank scaled with it, so both sides measure the same frequencies per pixel).
    textures::SelectionOptions small = base;
    small.render.width = small.render.height = int(*bw);
    small.render.spp = 64;
    for (double& c : small.bank.centres) c *= double(*bw) / 512.0;
    small.bank.fwhm *= double(*bw) / 512.0;
    const auto t0 = Clock::now();
    Result<textures::SelectionResult> fact = run(small);
    if (!fact) return report(fact.error());
    const double fact_s = ms_since(t0) / 1000;
    std::printf("%s at %ld x %ld, 64 spp: factorised direct light %.2f s\n%8s %12s %12s %9s %9s %10s\n", name.c_str(), *bw,
                *bw, fact_s, "bounces", "max |dC|", "max |dSPI|", "tex1", "tex2", "seconds");
    for (int bounces = 0; bounces <= 3; ++bounces) {
      // Row 0 is the factorised render again with other random numbers: the noise floor of the
      // comparison. Rows 1-3 path-trace every candidate with that many interreflections.
      textures::SelectionOptions o = small;
      o.render.bounces = bounces;
      if (bounces == 0) o.render.seed = 99;
      const auto t1 = Clock::now();
      Result<textures::SelectionResult> r = run(o);
      if (!r) return report(r.error());
      const double sec = ms_since(t1) / 1000;
      double dc, ds;
      compare(*r, *fact, dc, ds);
      std::printf("%8d %12.5f %12.5f %9s %9s %10.2f\n", bounces, dc, ds, r->texture1 == fact->texture1 ? "same" : "CHANGED",
                  r->texture2 == fact->texture2 ? "same" : "CHANGED", sec);
      out.push_back({{"mesh", name}, {"table", "bounces"}, {"bounces", bounces}, {"width", *bw},
                     {"max_abs_contrast_error", dc}, {"max_abs_pattern_index_error", ds},
                     {"texture1_same", r->texture1 == fact->texture1}, {"texture2_same", r->texture2 == fact->texture2},
                     {"seconds", sec}, {"seconds_factorised", fact_s}});
    }
  }
  if (auto json = args.value("json")) {
    if (Status s = write_text_file(*json, out.dump(2) + "\n"); !s) return report(s.error());
  }
  return kOk;
}

}  // namespace

int run_bench(const Args& args) {
  if (args.positional.empty()) {
    std::cerr << "lucent bench: name a benchmark: render, ao, textures, translucency, vertex or app\n";
    return kBadUsage;
  }
  const std::string what = args.positional[0];
  Args rest = args;
  rest.positional.erase(rest.positional.begin());
  if (what == "render") return bench_render(rest);
  if (what == "ao") return bench_ao(rest);
  if (what == "textures") return bench_textures(rest);
  if (what == "translucency") return bench_translucency(rest);
  if (what == "vertex") return bench_vertex(rest);
  if (what == "app") {
    // The application's frame times while a bake runs on its job thread: needs a display.
    const char* display = std::getenv("DISPLAY");
    if (!display || !*display)
      return report(Error::bad_input("lucent bench app: needs a display (run it under xvfb-run on a machine without one)"));
    if (rest.positional.size() > 1) return report(Error::bad_input("lucent bench app: at most one mesh"));
    if (!rest.positional.empty()) rest.values_["mesh"] = rest.positional.front();
    rest.positional.clear();
    rest.flags_["bench"] = true;
    if (!rest.value("out")) rest.values_["out"] = BenchDefaults::app_out;
    rest.options_ = &command("app").options;  // the application reads its own defaults
    return run_app(rest);
  }
  std::cerr << "lucent bench: unknown benchmark '" << what << "'; valid: render, ao, textures, translucency, app\n";
  return kBadUsage;
}

}  // namespace lucent::cli
