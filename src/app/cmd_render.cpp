#include <iostream>

#include "app/cli.h"
#include "app/scene_input.h"
#include "core/default_scene.h"
#include "io/mesh_import.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "render/gl_context.h"
#include "render/effect_choice.h"
#include "render/lambert_renderer.h"

#include <cstdio>

namespace lucent::cli {

std::vector<Option> stimulus_options() {
  // The defaults are StimulusSpec's and ward::Material's own, printed from them.
  const StimulusSpec d;
  auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  return {{"width", "W", "image width in pixels", std::to_string(d.width) + ", or the stimulus file's"},
          {"height", "H", "image height in pixels", std::to_string(d.height) + ", or the stimulus file's"},
          {"mode", "MODE", "reversed (Eq. 7), opaque (Eq. 6) or translucent (thickness, phase, oblique light)",
           ward::mode_name(d.material.mode)},
          {"lighting", "PRESET", lighting_preset_list(), preset_name(d.lighting)},
          {"environment", "FILE", "HDR map (.hdr, .exr) for diffused lighting", "procedural"},
          {"texture", "PNG", "print texture as albedo (the mesh needs UVs)", ""},
          {"rho-d", "X", "diffuse reflectance rho_d, 0..1", num(d.material.rho_d)},
          {"rho-s", "X", "specular reflectance rho_s, 0..1", num(d.material.rho_s)},
          {"alpha", "X", "roughness alpha, 1e-4..1", num(d.material.alpha)},
          {"exposure", "EV", "display exposure in stops (PNG only)", num(d.exposure)},
          {"pixel-samples", "N", "the shader's samples per pixel, a square (1: the pixel centre; the reference uses --spp)",
           std::to_string(d.pixel_samples) + ", or the stimulus file's"}};
}

Result<std::vector<StimulusSpec>> stimuli_from_args(const Args& args) {
  std::vector<StimulusSpec> specs;
  for (const std::string& p : args.positional) {
    if (std::filesystem::path(p).extension() == ".toml") {
      Result<StimulusSpec> s = load_stimulus(p);
      if (!s) return s.error();
      specs.push_back(std::move(s).value());
    } else {
      StimulusSpec s;
      s.mesh = p;
      s.name = std::filesystem::path(p).stem().string();
      specs.push_back(s);
    }
  }
  if (specs.empty()) {
    StimulusSpec s;
    s.name = "default";
    specs.push_back(s);
  }
  for (StimulusSpec& s : specs) {
    if (args.value("width")) {
      Result<long> w = args.integer("width", s.width, 1, 16384);
      if (!w) return w.error();
      s.width = int(*w);
    }
    if (args.value("height")) {
      Result<long> h = args.integer("height", s.height, 1, 16384);
      if (!h) return h.error();
      s.height = int(*h);
    }
    if (auto m = args.value("mode")) {
      if (!ward::parse_mode(*m, s.material.mode))
        return Error::bad_input("--mode: '" + *m + "' is not " + ward::kModeList);
    }
    if (auto l = args.value("lighting")) {
      Result<LightingPreset> p = parse_preset(*l);
      if (!p) return Error::bad_input("--lighting: " + p.error().message);
      s.lighting = *p;
    }
    if (args.value("pixel-samples")) {
      Result<long> n = args.integer("pixel-samples", s.pixel_samples, 1, kMaxPixelSamples);
      if (!n) return n.error();
      if (Result<int> grid = pixel_sample_grid(int(*n)); !grid) return Error::bad_input("--pixel-samples: " + grid.error().message);
      s.pixel_samples = int(*n);
    }
    if (auto e = args.value("environment")) s.environment = *e;
    if (auto t = args.value("texture")) s.texture = *t;
    struct {
      const char* name;
      float* field;
      double lo, hi;
    } nums[] = {{"rho-d", &s.material.rho_d, 0, 1}, {"rho-s", &s.material.rho_s, 0, 1},
                {"alpha", &s.material.alpha, ward::kMinAlpha, 1}, {"exposure", &s.exposure, -20, 20}};
    for (auto& n : nums) {
      Result<double> v = args.number(n.name, *n.field, n.lo, n.hi);
      if (!v) return v.error();
      *n.field = float(*v);
    }
  }
  return specs;
}

Result<Mesh> mesh_or_default_scene(const std::string& path) {
  if (path.empty()) return make_default_scene();
  Result<ImportedMesh> m = import_mesh(path, {.flip_inward = true});
  if (!m) return m.error();
  return std::move(m->mesh);
}

int run_render(const Args& args) {
  auto out = args.value("out");
  if (!out) {
    std::cerr << "lucent render: --out IMAGE (or --out DIR for several stimuli) is required\n";
    return kBadUsage;
  }
  Result<std::vector<StimulusSpec>> specs = stimuli_from_args(args);
  if (!specs) return report(specs.error());
  const bool many = specs->size() > 1;
  if (many) {
    if (Status s = ensure_directory(*out); !s) return report(s.error());
  }
  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());

  if (args.flag("lambert")) {  // the plain geometry preview
    for (const StimulusSpec& spec : *specs) {
      Result<LoadedStimulus> stim = load_stimulus_files(spec);
      if (!stim) return report(stim.error());
      const StimulusScene sc = stim->scene();
      Result<Image> img = render_lambert(*stim->mesh, sc.camera, LambertParams{}, {spec.width, spec.height});
      if (!img) return report(img.error());
      const std::filesystem::path file = many ? std::filesystem::path(*out) / (spec.name + ".png") : std::filesystem::path(*out);
      if (Status s = write_image(file, *img); !s) return report(s.error());
      std::cout << "wrote " << file.string() << "\n";
    }
    return kOk;
  }
  StimulusRenderer renderer;  // one program cache for the whole set
  const std::string ext = many ? args.text("format") : "";
  if (many && ext != "png" && ext != "exr") return report(Error::bad_input("--format: '" + ext + "' is not png or exr"));
  const std::string effects_mode = args.text("effects");
  if (effects_mode != "all" && effects_mode != "auto")
    return report(Error::bad_input("--effects: '" + effects_mode + "' is not all or auto"));
  Result<double> tolerance = args.number("tolerance", 0.0, 10.0);
  if (!tolerance) return report(tolerance.error());
  for (const StimulusSpec& spec : *specs) {
    Result<LoadedStimulus> stim = load_stimulus_files(spec);
    if (!stim) return report(stim.error());
    const std::filesystem::path file = many ? std::filesystem::path(*out) / (spec.name + "." + ext) : std::filesystem::path(*out);
    std::optional<Effects> fx;
    if (effects_mode == "auto") {
      Result<EffectChoice> ch = choose_effects(renderer, *stim, *tolerance);
      if (!ch) return report(ch.error());
      fx = ch->chosen;
      std::printf("%s: effects auto (tolerance %.4g on a 160 x 120 probe):", spec.name.c_str(), *tolerance);
      for (const EffectChoice::Item& it : ch->items)
        std::printf(" %s %s (%.4f)", it.kept ? "kept" : "left out", it.name.c_str(), it.difference);
      if (ch->items.empty()) std::printf(" nothing optional to leave out");
      std::printf("; %.4f from all effects; %.2f -> %.2f ms a frame (%.0f %% saved)\n", ch->difference, ch->ms_full,
                  ch->ms_chosen, ch->ms_full > 0 ? 100.0 * (1.0 - ch->ms_chosen / ch->ms_full) : 0.0);
    }
    if (Status s = render_stimulus_to_file(renderer, *stim, file, fx); !s) return report(s.error());
    std::cout << "wrote " << file.string() << " (" << spec.width << "x" << spec.height << ", "
              << fx.value_or(effects_for(spec.material, stim->scene().lighting, stim->texture.has_value())).name() << ", "
              << preset_name(spec.lighting) << ")\n";
  }
  return kOk;
}

}  // namespace lucent::cli
