// `lucent bench translucency`: what each real-time approximation costs against the path-traced
// reference, and what the reference itself costs per sample count.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/contact_sheet.h"
#include "core/check.h"
#include "app/progress.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "pathtrace/compare.h"
#include "pathtrace/effects.h"
#include "pathtrace/stimulus_reference.h"
#include "render/gl.h"
#include "render/gl_context.h"
#include "render/gl_util.h"

namespace lucent::cli {

namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int bench_translucency(const Args& args) {
  Args stim_args = args;  // --lighting is a list here, not one preset
  stim_args.values_.erase("lighting");
  Result<std::vector<StimulusSpec>> specs = stimuli_from_args(stim_args);
  if (!specs) return report(specs.error());
  Result<long> ref_spp = args.integer("reference-spp", BenchDefaults::translucency_reference_spp, 4, 1 << 20);
  if (!ref_spp) return report(ref_spp.error());
  Result<long> max_spp = args.integer("max-spp", 1, 1 << 20);
  if (!max_spp) return report(max_spp.error());
  Result<long> frames = args.integer("frames", BenchDefaults::translucency_frames, 1, 10000);
  if (!frames) return report(frames.error());
  const std::vector<std::string> lightings = split_list(args.value_or("lighting", BenchDefaults::translucency_lightings));
  const std::vector<std::string> media = split_list(args.text("media"));
  for (const std::string& l : lightings)
    if (Result<LightingPreset> p = parse_preset(l); !p) return report(Error::bad_input("--lighting: " + p.error().message));
  // "stimulus": each stimulus file's own [medium] (an anisotropic one, say), refused where one has none.
  for (const std::string& m : media) {
    if (m == "stimulus") {
      for (const StimulusSpec& sp : *specs)
        if (!sp.medium)
          return report(Error::bad_input("--media stimulus: " + sp.name + " has no [medium] section"));
      continue;
    }
    if (Result<Medium> p = medium_preset(m); !p) return report(Error::bad_input("--media: " + p.error().message));
  }
  const std::filesystem::path out = args.value_or("out", BenchDefaults::translucency_out);
  if (Status s = ensure_directory(out); !s) return report(s.error());

  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());
  const GlContextInfo info = (*ctx)->info();
  StimulusRenderer renderer;
  std::printf("lucent bench translucency: reference %ld spp; real-time on %s\n", *ref_spp, info.renderer.c_str());
  std::printf("%-16s %-9s %-10s %-26s %9s %10s %8s %8s %8s %8s %8s\n", "mesh", "lighting", "medium", "method", "time",
              "rel RMSE", "scale", "Mich.", "SPI", "edge", "effect");

  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::vector<Image>> sheet_rows;
  std::vector<std::string> sheet_labels;
  for (const StimulusSpec& base : *specs) {
    for (const std::string& lname : lightings) {
      for (const std::string& mname : media) {
        StimulusSpec spec = base;
        spec.lighting = LUCENT_VALUE(parse_preset(lname));
        if (mname != "stimulus") {
          spec.medium = LUCENT_VALUE(medium_preset(mname));
          if (base.medium) spec.medium->size_mm = base.medium->size_mm;
        }
        if (!args.value("width")) spec.width = 160;
        if (!args.value("height")) spec.height = 120;
        Result<LoadedStimulus> stim = load_stimulus_files(spec);
        if (!stim) return report(stim.error());
        Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(*stim);
        if (!ref) return report(ref.error());
        const std::string mesh_name = spec.mesh ? spec.mesh->stem().string() : "default";
        // The reference: its own seed, never one of the rows'.
        ref->options.seed = 1000003;
        Result<std::unique_ptr<pathtrace::PathTracer>> rpt = pathtrace::PathTracer::build(ref->scene, ref->options, mesh_name);
        if (!rpt) return report(rpt.error());
        pathtrace::Accumulator racc(spec.width, spec.height);
        ProgressBar bar;
        pathtrace::Control ctl;
        const auto tr0 = Clock::now();
        ctl.progress = [&](double f) { bar("reference", f); };
        if (Status s = (*rpt)->render(racc, 0, int(*ref_spp), ctl); !s) return report(s.error());
        bar("done", 1.0);
        if (bar.tty) std::fprintf(stderr, "\n");
        const double ref_seconds = std::chrono::duration<double>(Clock::now() - tr0).count();
        const Image R = racc.image();
        const float exposure = float(std::log2(pathtrace::reference_exposure(R)));
        std::vector<Image> tiles = {scaled_display(R, 1.0, exposure)};
        std::vector<Image> errors;
        // `full_error`: for a row that leaves an effect out, the unscaled error of the full path
        // tracer at the same spp and seed; the row then also gets the effect's contribution.
        auto add_row = [&](const std::string& method, int spp, double seconds, double ms, const Image& x,
                           double full_error = -1.0) -> Status {
          Result<pathtrace::Comparison> c = pathtrace::compare_images(R, x);
          if (!c) return c.error();
          char t[32], eff[32] = "";
          if (ms >= 0) std::snprintf(t, sizeof t, "%.2f ms", ms);
          else std::snprintf(t, sizeof t, "%.2f s", seconds);
          // What the effect changes, with the noise the two rows share taken out: both are the
          // same seed's render, so error^2 = bias^2 + noise^2 for the reduced one, noise^2 for the full.
          const double contribution =
              full_error >= 0.0 ? std::sqrt(std::max(0.0, c->unscaled_relative_rmse * c->unscaled_relative_rmse -
                                                              full_error * full_error))
                                : -1.0;
          if (contribution >= 0.0) std::snprintf(eff, sizeof eff, " %8.4f", contribution);
          std::printf("%-16s %-9s %-10s %-26s %9s %10.4f %8.3f %8.3f %8.3f %8.4f%s\n", mesh_name.c_str(), lname.c_str(),
                      mname.c_str(), method.c_str(), t, c->relative_rmse, c->scale, c->michelson_approx,
                      c->shading_pattern_index, c->edge_rmse, eff);
          rows.push_back({{"mesh", mesh_name}, {"lighting", lname}, {"medium", mname}, {"method", method}, {"spp", spp},
                          {"seconds", seconds}, {"ms_per_frame", ms}, {"relative_rmse", c->relative_rmse},
                          {"rmse", c->rmse}, {"scale", c->scale}, {"michelson", c->michelson_approx},
                          {"michelson_reference", c->michelson_reference}, {"shading_pattern_index", c->shading_pattern_index},
                          {"edge_profile", c->edge_approx}, {"edge_profile_reference", c->edge_reference},
                          {"edge_rmse", c->edge_rmse}, {"reference_spp", *ref_spp}, {"reference_seconds", ref_seconds},
                          {"reference_noise", racc.noise()}, {"mask_iou", c->silhouette_iou},
                          {"unscaled_relative_rmse", c->unscaled_relative_rmse}, {"display_rmse", c->display_rmse}});
          if (contribution >= 0.0) rows.back()["contribution"] = contribution;
          tiles.push_back(scaled_display(x, c->scale, exposure));
          errors.push_back(pathtrace::error_map(R, x, c->scale));
          return {};
        };
        // The real-time variants: the shader as the stimulus sets it, opaque (Eq. 6), reversed
        // (Eq. 3/7) and translucent, with and without the specular lobe, and the translucent mode
        // without each of its new terms (attenuation along the path or thickness, the phase lobe).
        struct Variant {
          const char* name;
          ward::Mode mode;
          bool specular;
          bool thickness = true, phase = true;
          int map = kShadowMapSize;  // the depth map's side (lamps only)
          bool beer = false;         // Beer-Lambert's exp(-sigma_tr d) instead of the diffusion slab
          int samples = 0;           // samples per pixel; 0: the stimulus's own (16 by default)
          float share = -1.0f;       // the back form's share of the lit face's diffuse; < 0: Translucency's
        } variants[] = {{"shader opaque (Eq. 6)", ward::Mode::Opaque, true},
                        {"shader reversed (Eq. 3/7)", ward::Mode::Reversed, true},
                        {"shader translucent", ward::Mode::Translucent, true},
                        {"translucent, no attenuation", ward::Mode::Translucent, true, false, true},
                        {"translucent, isotropic", ward::Mode::Translucent, true, true, false},
                        {"shader opaque, no specular", ward::Mode::Opaque, false},
                        {"shader reversed, no spec.", ward::Mode::Reversed, false},
                        // The depth map's size against its time (the translucent mode's default is
                        // kShadowMapSize, the row "shader translucent").
                        {"translucent, depth map 256", ward::Mode::Translucent, true, true, true, 256},
                        {"translucent, depth map 512", ward::Mode::Translucent, true, true, true, 512},
                        {"translucent, depth map 2048", ward::Mode::Translucent, true, true, true, 2048},
                        {"translucent, depth map 4096", ward::Mode::Translucent, true, true, true, 4096},
                        {"translucent, Beer-Lambert", ward::Mode::Translucent, true, true, true, kShadowMapSize, true},
                        // Samples per pixel against their time (the stimulus's own: "shader translucent").
                        {"translucent, 1 sample/pixel", ward::Mode::Translucent, true, true, true, kShadowMapSize, false, 1},
                        {"translucent, 4 samples/pixel", ward::Mode::Translucent, true, true, true, kShadowMapSize, false, 4},
                        {"translucent, 64 samples/pixel", ward::Mode::Translucent, true, true, true, kShadowMapSize, false, 64},
                        {"reversed, 1 sample/pixel", ward::Mode::Reversed, true, true, true, kShadowMapSize, false, 1},
                        // The back form's share of the light entering at the lit face (0.5 in "shader translucent").
                        {"translucent, back share 0.25", ward::Mode::Translucent, true, true, true, kShadowMapSize, false, 0, 0.25f},
                        {"translucent, back share 1", ward::Mode::Translucent, true, true, true, kShadowMapSize, false, 0, 1.0f}};
        const RenderSize size{spec.width, spec.height};
        for (const Variant& v : variants) {
          if (v.map != kShadowMapSize && lname == "diffused") continue;  // no depth map under the environment
          renderer.set_shadow_map_size(v.map);
          LoadedStimulus moded = *stim;
          moded.spec.material.mode = v.mode;
          StimulusScene sc = moded.scene();
          if (!v.specular) sc.material.rho_s = 0.0f;
          if (!v.thickness) sc.translucency.sigma_tr = glm::vec3(0.0f);  // nothing falls along the path
          if (!v.phase) sc.translucency.g = 0.0f;
          if (v.beer) sc.translucency.slab_b = glm::vec3(0.0f);
          if (v.samples > 0) sc.pixel_samples = v.samples;
          if (v.share >= 0.0f) {
            if (lname == "diffused") continue;  // the environment's back form has no lit face
            sc.translucency.back_share = v.share;
          }
          // The time of the image as a stimulus gets it: every sample's pass and the read-back.
          std::vector<double> ms;
          Result<RenderOutput> img = Error::runtime("no frame");
          for (long f = -2; f < *frames; ++f) {
            const auto t0 = Clock::now();
            img = renderer.render(sc, size);
            if (!img) return report(img.error());
            if (f >= 0) ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          }
          std::sort(ms.begin(), ms.end());
          if (Status s = add_row(v.name, 0, ms[ms.size() / 2] / 1000.0, ms[ms.size() / 2], img->color); !s)
            return report(s.error());
        }
        // The path tracer at `spp` with a seed of that row's own and the given physics, as a row.
        auto trace_row = [&](const std::string& method, long spp, const pathtrace::Physics& physics,
                             double full_error = -1.0) -> Status {
          pathtrace::ReferenceOptions o = ref->options;
          o.seed = uint64_t(spp) * 7919u;
          o.physics = physics;
          Result<std::unique_ptr<pathtrace::PathTracer>> pt = pathtrace::PathTracer::build(ref->scene, o, mesh_name);
          if (!pt) return pt.error();
          pathtrace::Accumulator acc(spec.width, spec.height);
          const auto t0 = Clock::now();
          if (Status s = (*pt)->render(acc, 0, int(spp)); !s) return s;
          return add_row(method, int(spp), std::chrono::duration<double>(Clock::now() - t0).count(), -1, acc.image(),
                         full_error);
        };
        // The path tracer itself at 1, 4, 16, ... spp.
        long last = 1;
        double full_error = 0.0;
        for (long spp = 1; spp <= *max_spp; last = spp, spp *= 4) {
          if (Status s = trace_row("path tracer " + std::to_string(spp) + " spp", spp, ref->options.physics); !s)
            return report(s.error());
          full_error = rows.back()["unscaled_relative_rmse"].get<double>();
        }
        // What leaving each effect out costs: the path tracer at the largest row's spp and seed
        // without it, beside that row (the same noise, so the difference is the effect's).
        if (!args.flag("no-effects"))
          for (const pathtrace::EffectCost& e : pathtrace::scene_effects(ref->scene))
            if (Status s = trace_row("without " + e.name, last, e.physics, full_error); !s) return report(s.error());
        for (Image& e : errors) tiles.push_back(std::move(e));
        sheet_rows.push_back(std::move(tiles));
        sheet_labels.push_back(mesh_name + " / " + lname + " / " + mname);
      }
    }
  }
  // The contact sheet: per case the reference, each approximation at its best scale, then each
  // one's error map (black 0, white = half the reference's RMS).
  if (!sheet_rows.empty()) {
    const int tw = sheet_rows[0][0].width, th = sheet_rows[0][0].height, label = 18;
    size_t cols = 0;
    for (const auto& r : sheet_rows) cols = std::max(cols, r.size());
    Image sheet(int(cols) * tw, int(sheet_rows.size()) * (th + label), 3, 0.12f);
    for (size_t r = 0; r < sheet_rows.size(); ++r) {
      const int y0 = int(r) * (th + label);
      for (size_t c = 0; c < sheet_rows[r].size(); ++c)
        if (sheet_rows[r][c].width == tw && sheet_rows[r][c].height == th) paste(sheet, sheet_rows[r][c], int(c) * tw, y0 + label);
      if (Status s = draw_text(sheet, 4, y0 + label - 4, sheet_labels[r] + ": reference | the approximations | their errors",
                               12, 1, 1, 1);
          !s)
        return report(s.error());
    }
    if (Status s = write_image(out / "sheet.png", sheet); !s) return report(s.error());
  }
  nlohmann::json j = {{"renderer", info.renderer}, {"reference_spp", *ref_spp}, {"rows", rows}};
  if (Status s = write_text_file(out / "table.json", j.dump(2) + "\n"); !s) return report(s.error());
  std::printf("wrote %s and %s\n", (out / "table.json").string().c_str(), (out / "sheet.png").string().c_str());
  return kOk;
}

}  // namespace lucent::cli
