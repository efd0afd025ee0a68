// `lucent reference`: the path-traced reference of a stimulus file.
#include <chrono>
#include <cmath>
#include <iostream>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "core/platform.h"
#include "app/progress.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "io/mesh_write.h"
#include "pathtrace/effects.h"
#include "pathtrace/stimulus_reference.h"

namespace lucent::cli {

namespace {

std::atomic<bool> g_interrupted{false};
void on_interrupt(int) { g_interrupted = true; }

nlohmann::json vec_json(const glm::vec3& v) { return {v.x, v.y, v.z}; }

nlohmann::json physics_json(const pathtrace::Physics& p) {
  return {{"max_scatter", p.max_scatter}, {"boundary", p.boundary}, {"anisotropy", p.anisotropy},
          {"shadows", p.shadows}, {"interreflection", p.interreflection}, {"environment_detail", p.environment_detail}};
}

nlohmann::json medium_json(const Medium& m) {
  return {{"preset", m.preset}, {"sigma_s_per_mm", vec_json(m.sigma_s)}, {"sigma_a_per_mm", vec_json(m.sigma_a)},
          {"g", m.g}, {"ior", m.ior}, {"roughness", m.roughness}, {"size_mm", m.size_mm}};
}

// The scene as the tracer sees it, for another renderer (scripts/cycles_reference.py): the mesh in
// its own units with the normals the tracer shades with (FILE.obj beside FILE.json), the camera,
// the lamp, and the medium's coefficients per mesh unit. Only directional booths: the
// environment's mapping is Lucent's own.
Status export_scene(const std::filesystem::path& json_path, const pathtrace::ReferenceScene& scene,
                    const pathtrace::ReferenceOptions& options, const std::string& source) {
  if (scene.light.kind != pathtrace::Light::Kind::Directional)
    return Error::bad_input("--export-scene: " + source + " is lit by the environment; only a lamp (front, back, top, "
                            "directional) can be exported");
  if (scene.texture) return Error::bad_input("--export-scene: " + source + " is textured; only a plain medium can be exported");
  Mesh mesh = *scene.mesh;
  if (!mesh.has_normals()) compute_smooth_normals(mesh);
  mesh.uvs.clear();
  std::filesystem::path obj = json_path;
  obj.replace_extension(".obj");
  if (Status s = write_mesh_file(obj, mesh); !s) return s;
  const Medium& m = scene.medium;
  const float mm = pathtrace::mm_per_unit(mesh, m.size_mm);
  const Camera& c = scene.camera;
  nlohmann::json j = {
      {"source", source},
      {"mesh", obj.filename().string()},
      {"width", options.width},
      {"height", options.height},
      {"camera", {{"eye", vec_json(c.eye)}, {"target", vec_json(c.target)}, {"up", vec_json(c.up)},
                  {"vertical_fov_deg", c.vertical_fov_deg}}},
      {"light", {{"kind", "directional"}, {"direction", vec_json(scene.light.direction)},
                 {"radius_deg", scene.light.radius_deg}, {"irradiance", vec_json(scene.light.irradiance)}}},
      {"background", vec_json(scene.background)},
      {"medium", {{"sigma_s_per_unit", vec_json(m.sigma_s * mm)}, {"sigma_a_per_unit", vec_json(m.sigma_a * mm)},
                  {"g", m.g}, {"ior", m.ior}, {"ggx_alpha", m.roughness}, {"mm_per_unit", mm},
                  {"preset", m.preset}}}};
  return write_text_file(json_path, j.dump(2) + "\n");
}

}  // namespace

int run_reference(const Args& args) {
  auto out = args.value("out");
  if (!out) {
    std::cerr << "lucent reference: --out IMAGE.exr|png is required\n";
    return kBadUsage;
  }
  const std::filesystem::path out_path(*out);
  if (out_path.extension() != ".exr" && out_path.extension() != ".png")
    return report(Error::bad_input("--out: " + *out + " must end in .exr (linear) or .png (display)"));
  Result<long> spp = args.integer("spp", 1, 1 << 20);
  if (!spp) return report(spp.error());
  Result<long> seed = args.integer("seed", 0, 1L << 40);
  if (!seed) return report(seed.error());
  Result<long> threads = args.integer("threads", 0, 1024);
  if (!threads) return report(threads.error());
  Result<std::vector<StimulusSpec>> specs = stimuli_from_args(args);
  if (!specs) return report(specs.error());
  StimulusSpec& spec = specs->front();
  Medium fallback;
  if (auto p = args.value("medium")) {
    Result<Medium> m = medium_preset(*p);
    if (!m) return report(Error::bad_input("--medium: " + m.error().message));
    spec.medium = *m;
  }
  if (!spec.medium) spec.medium = medium_preset("marble").value();
  Result<LoadedStimulus> stim = load_stimulus_files(spec);
  if (!stim) return report(stim.error());
  Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(*stim);
  if (!ref) return report(ref.error());
  ref->options.seed = uint64_t(*seed);
  ref->options.threads = int(*threads);
  const std::string source = spec.mesh ? spec.mesh->string() : "the default scene";
  const std::string effects = args.text("effects");
  Result<double> tolerance = args.number("tolerance", 0.0, 10.0);
  if (!tolerance) return report(tolerance.error());
  Result<long> pilot_spp = args.integer("pilot-spp", 2, 1 << 16);
  if (!pilot_spp) return report(pilot_spp.error());
  if (effects != "auto" && effects != "report") {
    Result<pathtrace::Physics> ph = pathtrace::parse_physics(effects);
    if (!ph) return report(ph.error());
    ref->options.physics = *ph;
  }
  Result<std::unique_ptr<pathtrace::PathTracer>> pt = pathtrace::PathTracer::build(ref->scene, ref->options, source);
  if (!pt) return report(pt.error());
  if (auto ex = args.value("export-scene")) {
    if (std::filesystem::path(*ex).extension() != ".json")
      return report(Error::bad_input("--export-scene: " + *ex + " must end in .json"));
    if (Status s = export_scene(*ex, ref->scene, ref->options, source); !s) return report(s.error());
    std::printf("wrote %s and its mesh\n", ex->c_str());
  }

  platform::on_interrupt(on_interrupt);
  ProgressBar bar;
  nlohmann::json effects_json;
  if (effects == "auto" || effects == "report") {
    // A pilot at a quarter of the size: what each effect changes, and what it costs.
    pathtrace::ReferenceOptions pilot = ref->options;
    pilot.width = std::max(16, pilot.width / 4);
    pilot.height = std::max(16, pilot.height / 4);
    pathtrace::Control ctl;
    ctl.cancel = &g_interrupted;
    ctl.progress = [&](double f) { bar("effects", f); };
    Result<pathtrace::EffectReport> rep = pathtrace::measure_effects(ref->scene, pilot, int(*pilot_spp), source, ctl);
    if (!rep) return report(g_interrupted ? Error::runtime("reference: interrupted; nothing was written") : rep.error());
    const pathtrace::Physics chosen = pathtrace::choose_physics(*rep, *tolerance);
    if (bar.tty) std::fprintf(stderr, "\n");
    std::printf("effects (pilot %dx%d, %ld spp; noise floor %.4f, full render %.2f s):\n", pilot.width, pilot.height,
                *pilot_spp, rep->noise_floor, rep->full_seconds);
    std::printf("  %-32s %10s %13s %9s %s\n", "left out", "error", "contribution", "time", effects == "auto" ? "kept?" : "");
    nlohmann::json rows = nlohmann::json::array();
    for (const pathtrace::EffectCost& e : rep->effects) {
      const bool dropped = effects == "auto" && e.contribution <= *tolerance;
      std::printf("  %-32s %10.4f %13.4f %8.2fs %s\n", e.name.c_str(), e.error, e.contribution, e.seconds,
                  effects == "auto" ? (dropped ? "left out" : "kept") : "");
      rows.push_back({{"effect", e.name}, {"error", e.error}, {"contribution", e.contribution}, {"seconds", e.seconds},
                      {"left_out", dropped}});
    }
    effects_json = {{"mode", effects}, {"tolerance", *tolerance}, {"pilot_spp", *pilot_spp},
                    {"noise_floor", rep->noise_floor}, {"full_seconds", rep->full_seconds}, {"effects", rows}};
    if (effects == "auto") {
      ref->options.physics = chosen;
      pt = pathtrace::PathTracer::build(ref->scene, ref->options, source);
      if (!pt) return report(pt.error());
    }
  }
  pathtrace::Accumulator acc(ref->options.width, ref->options.height);
  const auto t0 = std::chrono::steady_clock::now();
  // Passes of doubling size, so that progress and the ETA move evenly from the start.
  const int total = int(*spp);
  for (int done = 0, pass = 1; done < total; pass = std::min(pass * 2, 64)) {
    const int n = std::min(pass, total - done);
    pathtrace::Control ctl;
    ctl.cancel = &g_interrupted;
    const int base = done;
    ctl.progress = [&](double f) { bar("tracing", (base + f * n) / total); };
    if (Status s = (*pt)->render(acc, done, n, ctl); !s) {
      std::cerr << "\n";
      return report(g_interrupted ? Error::runtime("reference: interrupted; nothing was written") : s.error());
    }
    done += n;
  }
  bar("done", 1.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (bar.tty) std::fprintf(stderr, "\n");

  if (Status s = write_stimulus_image(out_path, acc.image(), spec.exposure); !s) return report(s.error());
  nlohmann::json j = {{"stimulus", spec.name},
                      {"image", out_path.filename().string()},
                      {"width", acc.width},
                      {"height", acc.height},
                      {"spp", acc.samples},
                      {"seconds", seconds},
                      {"noise_rms_standard_error", acc.noise()},
                      {"seed", *seed},
                      {"lighting", preset_name(spec.lighting)},
                      {"medium", medium_json(ref->scene.medium)},
                      {"events", acc.events},
                      {"leaked_paths", acc.leaks},
                      {"cut_paths", acc.cut},
                      {"physics", physics_json(ref->options.physics)}};
  if (!effects_json.is_null()) j["effects"] = effects_json;
  std::filesystem::path side = out_path;
  side.replace_extension(".json");
  if (Status s = write_text_file(side, j.dump(2) + "\n"); !s) return report(s.error());
  std::printf("wrote %s (%dx%d, %d spp, %.1f s, noise %.4g) and %s\n", out_path.string().c_str(), acc.width,
              acc.height, acc.samples, seconds, acc.noise(), side.filename().string().c_str());
  return kOk;
}

}  // namespace lucent::cli
