// `lucent fit`: the shader's parameters fitted to the path-traced reference of a stimulus.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/progress.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "pathtrace/fit.h"
#include "pathtrace/stimulus_reference.h"
#include "render/gl_context.h"

namespace lucent::cli {

namespace {

nlohmann::json material_json(const ward::Material& m, const Translucency& t) {
  nlohmann::json j = {{"mode", ward::mode_name(m.mode)}, {"rho_d", m.rho_d}, {"rho_s", m.rho_s},
                      {"alpha", m.alpha}, {"absorption", m.absorption}, {"incident", m.incident}, {"ambient", m.ambient}};
  if (m.mode == ward::Mode::Translucent) {
    j["boundary_roughness"] = t.boundary.roughness;
    j["back_share"] = t.back_share;
  }
  return j;
}

}  // namespace

int run_fit(const Args& args) {
  Result<long> spp = args.integer("spp", 1, 1 << 20);
  if (!spp) return report(spp.error());
  Result<long> evals = args.integer("max-evaluations", 1, 100000);
  if (!evals) return report(evals.error());
  const std::string mode = args.text("fit-mode");
  if (mode != "all" && mode != "both" && mode != "reversed" && mode != "opaque" && mode != "translucent")
    return report(Error::bad_input("--fit-mode: '" + mode + "' is not all, both, reversed, opaque or translucent"));
  Result<std::vector<StimulusSpec>> specs = stimuli_from_args(args);
  if (!specs) return report(specs.error());
  StimulusSpec spec = specs->front();
  if (!args.value("width") && !args.value("reference")) spec.width = std::min(spec.width, 200);
  if (!args.value("height") && !args.value("reference")) spec.height = std::min(spec.height, 150);
  if (auto p = args.value("medium")) {
    Result<Medium> m = medium_preset(*p);
    if (!m) return report(Error::bad_input("--medium: " + m.error().message));
    spec.medium = *m;
  }
  if (!spec.medium) spec.medium = medium_preset("marble").value();

  Image reference;
  if (auto file = args.value("reference")) {
    Result<Image> r = read_image(*file);
    if (!r) return report(r.error());
    if (r->channels != 4) return report(Error::bad_input(*file + ": the reference must be RGBA (lucent reference --out X.exr)"));
    reference = std::move(r).value();
    spec.width = reference.width;
    spec.height = reference.height;
  }
  Result<LoadedStimulus> stim = load_stimulus_files(spec);
  if (!stim) return report(stim.error());
  if (reference.empty()) {
    Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(*stim);
    if (!ref) return report(ref.error());
    Result<std::unique_ptr<pathtrace::PathTracer>> pt =
        pathtrace::PathTracer::build(ref->scene, ref->options, spec.mesh ? spec.mesh->string() : "the default scene");
    if (!pt) return report(pt.error());
    pathtrace::Accumulator acc(spec.width, spec.height);
    ProgressBar bar;
    pathtrace::Control ctl;
    ctl.progress = [&](double f) { bar("reference", f); };
    if (Status s = (*pt)->render(acc, 0, int(*spp), ctl); !s) return report(s.error());
    bar("done", 1.0);
    if (bar.tty) std::fprintf(stderr, "\n");
    reference = acc.image();
  }

  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());
  StimulusRenderer renderer;
  pathtrace::FitOptions fo;
  fo.max_evaluations = int(*evals);
  nlohmann::json rows = nlohmann::json::array();
  std::optional<pathtrace::FitResult> best;
  // The shader's image is fitted as a stimulus shows it: n x n samples per pixel (the G-buffer at
  // n times the size, box-filtered by the fit).
  Result<int> grid = pixel_sample_grid(spec.pixel_samples);
  if (!grid) return report(grid.error());
  // Four float images of n^2 times the pixels: above 16 Mpixel (1 GiB), fewer samples.
  const int asked = *grid;
  while (*grid > 1 && double(spec.width) * spec.height * *grid * *grid > double(1 << 24)) --*grid;
  if (*grid != asked)
    std::printf("fitting with %d x %d samples per pixel (%d x %d would need a G-buffer over 16 Mpixel)\n", *grid, *grid,
                asked, asked);
  std::printf("%-11s %10s %10s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s\n", "mode", "error", "fitted", "rho_d", "rho_s",
              "alpha", "a", "L_i", "k_a", "rough", "share", "evals", "s");
  for (ward::Mode m : {ward::Mode::Reversed, ward::Mode::Opaque, ward::Mode::Translucent}) {
    const bool paper = m != ward::Mode::Translucent;
    if (mode != "all" && !(mode == "both" && paper) && mode != ward::mode_name(m)) continue;
    // The scene as the mode draws it (the translucent one with the thickness behind each vertex,
    // the opaque and translucent ones with AO under the environment).
    stim->spec.material.mode = m;
    StimulusScene sc = stim->scene();
    stim->spec.material.mode = spec.material.mode;
    Effects fx = effects_for(sc.material, sc.lighting, stim->texture.has_value());
    fx = fx.with(Effects::Specular).with(Effects::Ambient);  // the fit may turn both up from zero
    sc.effects_override = fx;
    if (m == ward::Mode::Translucent && sc.material.rho_s <= 0.0f) sc.material.rho_s = 1.0f;  // its boundary reflects
    Result<RenderOutput> g = renderer.render(sc, {spec.width * *grid, spec.height * *grid}, true);
    if (!g) return report(g.error());
    Result<pathtrace::FitResult> r = pathtrace::fit_shader(reference, *g, sc, fo);
    if (!r) return report(r.error());
    const ward::Material& f = r->fitted;
    const Translucency& ft = r->fitted_medium;
    std::printf("%-11s %10.4f %10.4f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f", ward::mode_name(m), r->error_start,
                r->error_fitted, f.rho_d, f.rho_s, f.alpha, f.absorption, f.incident, f.ambient);
    if (paper) std::printf(" %6s %6s", "-", "-");
    else std::printf(" %6.3f %6.3f", ft.boundary.roughness, ft.back_share);
    std::printf(" %6d %6.2f\n", r->evaluations, r->seconds);
    rows.push_back({{"start", material_json(r->start, r->start_medium)}, {"fitted", material_json(f, ft)},
                    {"error_start", r->error_start},
                    {"error_fitted", r->error_fitted}, {"scale", r->scale}, {"evaluations", r->evaluations},
                    {"seconds", r->seconds}, {"stopped", r->stopped}});
    if (!best || r->error_fitted < best->error_fitted) best = *r;
  }
  if (auto json = args.value("json")) {
    nlohmann::json j = {{"stimulus", spec.name}, {"lighting", preset_name(spec.lighting)},
                        {"medium", spec.medium->preset}, {"reference_spp", args.value("reference") ? 0 : *spp},
                        {"pixel_samples", *grid * *grid},
                        {"width", spec.width}, {"height", spec.height}, {"fits", rows}};
    if (Status s = write_text_file(*json, j.dump(2) + "\n"); !s) return report(s.error());
  }
  if (auto out = args.value("write")) {
    StimulusSpec fitted = spec;
    fitted.material = best->fitted;
    if (best->fitted.mode == ward::Mode::Translucent) {
      fitted.boundary_roughness = best->fitted_medium.boundary.roughness;
      fitted.back_share = best->fitted_medium.back_share;
    }
    fitted.name = spec.name + "-fitted";
    // The fit is blind to the overall exposure: fold its scale into the display exposure.
    if (best->scale > 0) fitted.exposure = spec.exposure + float(std::log2(best->scale));
    if (Status s = write_text_file(*out, "# Fitted by lucent fit to the path-traced reference (relative RMSE " +
                                             std::to_string(best->error_fitted) + ")\n" + stimulus_to_toml(fitted));
        !s)
      return report(s.error());
    std::printf("wrote %s\n", out->c_str());
  }
  return kOk;
}

}  // namespace lucent::cli
