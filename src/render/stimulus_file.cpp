#include "render/stimulus_file.h"
#include "core/check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/default_scene.h"
#include "io/detail/toml_fields.h"
#include "io/image_io.h"
#include "io/mesh_import.h"
#include "bake/ao_integrator.h"
#include "raytrace/thickness.h"

namespace lucent {

glm::vec3 view_direction(float az, float el) {
  const float a = az * 0.0174532925f, e = el * 0.0174532925f;
  return {std::sin(a) * std::cos(e), std::sin(e), std::cos(a) * std::cos(e)};
}

#define LUCENT_TRY(var, expr)             \
  auto var##_r = (expr);                  \
  if (!var##_r) return var##_r.error();   \
  auto var = std::move(var##_r).value()

Result<StimulusSpec> load_stimulus(const std::filesystem::path& path) {
  Result<toml::table> parsed = toml_fields::parse_file(path.string());
  if (!parsed) return parsed.error();
  const toml_fields::Reader r(path.string(), *parsed);
  for (auto [table, keys] : std::initializer_list<std::pair<const char*, std::set<std::string>>>{
           {"", {"stimulus", "material", "lighting", "camera", "image", "medium"}},
           {"stimulus", {"name", "mesh", "texture", "flip_inward"}},
           {"material", {"mode", "rho_d", "rho_s", "alpha", "absorption", "incident", "ambient", "base_color",
                         "boundary_roughness", "back_share"}},
           {"lighting", {"preset", "direction", "environment", "lamp_radius_deg", "shadows", "occlusion"}},
           {"medium", {"preset", "sigma_s", "sigma_a", "g", "ior", "roughness", "size_mm"}},
           {"camera", {"azimuth_deg", "elevation_deg", "fov_deg", "margin", "target", "local_target", "local_margin"}},
           {"image", {"width", "height", "exposure", "background", "samples"}}}) {
    if (Status s = r.only_keys(table, keys); !s) return s.error();
  }
  const std::filesystem::path base = path.parent_path();
  auto rel = [&](const std::string& p) -> std::optional<std::filesystem::path> {
    if (p.empty()) return std::nullopt;
    std::filesystem::path q(p);
    return q.is_absolute() ? q : base / q;
  };

  StimulusSpec s;
  LUCENT_TRY(name, r.string("stimulus.name", path.stem().string()));
  s.name = name;
  LUCENT_TRY(mesh, r.string("stimulus.mesh", ""));
  s.mesh = rel(mesh);
  LUCENT_TRY(texture, r.string("stimulus.texture", ""));
  s.texture = rel(texture);
  LUCENT_TRY(flip, r.boolean("stimulus.flip_inward", true));
  s.flip_inward = flip;

  ward::Material& m = s.material;
  LUCENT_TRY(mode, r.choice("material.mode", "reversed", {"reversed", "opaque", "translucent"}));
  ward::parse_mode(mode, m.mode);
  LUCENT_TRY(rho_d, r.number("material.rho_d", m.rho_d, 0.0, 1.0));
  LUCENT_TRY(rho_s, r.number("material.rho_s", m.rho_s, 0.0, 1.0));
  LUCENT_TRY(alpha, r.number("material.alpha", m.alpha, ward::kMinAlpha, 1.0));
  LUCENT_TRY(absorption, r.number("material.absorption", m.absorption, 0.0, 1.0));
  LUCENT_TRY(incident, r.number("material.incident", m.incident, 0.0, 100.0));
  LUCENT_TRY(ambient, r.number("material.ambient", m.ambient, 0.0, 10.0));
  LUCENT_TRY(base_color, r.numbers("material.base_color", {1.0, 1.0, 1.0}, 3, 0.0, 1.0));
  m.rho_d = float(rho_d);
  m.rho_s = float(rho_s);
  m.alpha = float(alpha);
  m.absorption = float(absorption);
  m.incident = float(incident);
  m.ambient = float(ambient);
  m.base_color = {float(base_color[0]), float(base_color[1]), float(base_color[2])};
  if (r.node("material.boundary_roughness")) {
    LUCENT_TRY(br, r.number("material.boundary_roughness", 0.0, 0.0, 1.0));
    s.boundary_roughness = float(br);
  }
  LUCENT_TRY(share, r.number("material.back_share", s.back_share, 0.0, 1.0));
  s.back_share = float(share);

  LUCENT_TRY(preset, r.choice("lighting.preset", "diffused", lighting_preset_names()));
  s.lighting = LUCENT_VALUE(parse_preset(preset));
  LUCENT_TRY(dir, r.numbers("lighting.direction", {0.3, 1.0, 0.4}, 3, -1e6, 1e6));
  s.light_direction = {float(dir[0]), float(dir[1]), float(dir[2])};
  if (s.lighting == LightingPreset::Directional && !(std::hypot(dir[0], dir[1], dir[2]) > 0.0))
    return Error::bad_input(r.where(r.node("lighting.direction"), "lighting.direction") + ": must not be zero");
  LUCENT_TRY(env, r.string("lighting.environment", ""));
  s.environment = rel(env);
  LUCENT_TRY(lamp, r.number("lighting.lamp_radius_deg", s.lamp_radius_deg, 0.01, 45.0));
  s.lamp_radius_deg = float(lamp);
  LUCENT_TRY(shadows, r.boolean("lighting.shadows", s.shadows));
  s.shadows = shadows;
  LUCENT_TRY(occlusion, r.boolean("lighting.occlusion", s.occlusion));
  s.occlusion = occlusion;

  if (r.node("medium")) {
    Medium md;
    LUCENT_TRY(mpreset, r.string("medium.preset", ""));
    if (!mpreset.empty()) {
      Result<Medium> p = medium_preset(mpreset);
      if (!p) return Error::bad_input(r.where(r.node("medium.preset"), "medium.preset") + ": " + p.error().message);
      md = *p;
    }
    LUCENT_TRY(ss, r.numbers("medium.sigma_s", {md.sigma_s.x, md.sigma_s.y, md.sigma_s.z}, 3, 0.0, 1e6));
    LUCENT_TRY(sa, r.numbers("medium.sigma_a", {md.sigma_a.x, md.sigma_a.y, md.sigma_a.z}, 3, 0.0, 1e6));
    LUCENT_TRY(g, r.number("medium.g", md.g, -0.9999, 0.9999));
    LUCENT_TRY(ior, r.number("medium.ior", md.ior, 1.0, 4.0));
    LUCENT_TRY(rough, r.number("medium.roughness", md.roughness, 0.0, 1.0));
    LUCENT_TRY(size, r.number("medium.size_mm", md.size_mm, 1e-3, 1e5));
    md.sigma_s = {float(ss[0]), float(ss[1]), float(ss[2])};
    md.sigma_a = {float(sa[0]), float(sa[1]), float(sa[2])};
    md.g = float(g);
    md.ior = float(ior);
    md.roughness = float(rough);
    md.size_mm = float(size);
    if (Status st = validate_medium(md, r.where(r.node("medium"), "medium")); !st) return st.error();
    s.medium = md;
  }

  LUCENT_TRY(az, r.number("camera.azimuth_deg", s.azimuth_deg, -360.0, 360.0));
  LUCENT_TRY(el, r.number("camera.elevation_deg", s.elevation_deg, -89.0, 89.0));
  LUCENT_TRY(fov, r.number("camera.fov_deg", s.fov_deg, 1.0, 120.0));
  LUCENT_TRY(margin, r.number("camera.margin", s.margin, 0.1, 10.0));
  LUCENT_TRY(target, r.numbers("camera.target", {0.5, 0.5, 0.5}, 3, -1.0, 2.0));
  s.target = {float(target[0]), float(target[1]), float(target[2])};
  if (r.node("camera.local_target")) {
    LUCENT_TRY(lt, r.numbers("camera.local_target", {0.5, 0.5, 0.5}, 3, -1.0, 2.0));
    s.local_target = glm::vec3(float(lt[0]), float(lt[1]), float(lt[2]));
  }
  LUCENT_TRY(lm, r.number("camera.local_margin", s.local_margin, 0.05, 10.0));
  s.local_margin = float(lm);
  s.azimuth_deg = float(az);
  s.elevation_deg = float(el);
  s.fov_deg = float(fov);
  s.margin = float(margin);

  LUCENT_TRY(w, r.integer("image.width", s.width, 1, 16384));
  LUCENT_TRY(h, r.integer("image.height", s.height, 1, 16384));
  LUCENT_TRY(exposure, r.number("image.exposure", 0.0, -20.0, 20.0));
  LUCENT_TRY(bg, r.numbers("image.background", {0.0, 0.0, 0.0}, 3, 0.0, 1e6));
  LUCENT_TRY(samples, r.integer("image.samples", s.pixel_samples, 1, kMaxPixelSamples));
  if (Result<int> grid = pixel_sample_grid(int(samples)); !grid)
    return Error::bad_input(r.where(r.node("image.samples"), "image.samples") + ": " + grid.error().message);
  s.pixel_samples = int(samples);
  s.width = int(w);
  s.height = int(h);
  s.exposure = float(exposure);
  s.background = {float(bg[0]), float(bg[1]), float(bg[2])};
  return s;
}

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a float, not an integer
  return s;
}
std::string vec(const glm::vec3& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }
// A TOML basic string: quotes and backslashes escaped, and the control characters TOML does not
// allow in one as \uXXXX (a name read from a file may hold any of them).
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (u < 0x20 || u == 0x7f) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04X", unsigned(u));
      q += esc;
    } else {
      q += c;
    }
  }
  return q + "\"";
}

}  // namespace

std::string stimulus_to_toml(const StimulusSpec& s) {
  std::string t = "[stimulus]\nname = " + quoted(s.name) + "\n";
  if (s.mesh) t += "mesh = " + quoted(std::filesystem::absolute(*s.mesh).string()) + "\n";
  if (s.texture) t += "texture = " + quoted(std::filesystem::absolute(*s.texture).string()) + "\n";
  t += std::string("flip_inward = ") + (s.flip_inward ? "true" : "false") + "\n";
  const ward::Material& m = s.material;
  t += "\n[material]\nmode = " + quoted(ward::mode_name(m.mode)) +
       "\nrho_d = " + num(m.rho_d) + "\nrho_s = " + num(m.rho_s) + "\nalpha = " + num(m.alpha) +
       "\nabsorption = " + num(m.absorption) + "\nincident = " + num(m.incident) + "\nambient = " + num(m.ambient) +
       "\nbase_color = " + vec(m.base_color) + "\nback_share = " + num(s.back_share) + "\n";
  if (s.boundary_roughness) t += "boundary_roughness = " + num(*s.boundary_roughness) + "\n";
  t += "\n[lighting]\npreset = " + quoted(preset_name(s.lighting)) + "\ndirection = " + vec(s.light_direction) +
       "\nlamp_radius_deg = " + num(s.lamp_radius_deg) + "\nshadows = " + (s.shadows ? "true" : "false") +
       "\nocclusion = " + (s.occlusion ? "true" : "false") + "\n";
  if (s.environment) t += "environment = " + quoted(std::filesystem::absolute(*s.environment).string()) + "\n";
  t += "\n[camera]\nazimuth_deg = " + num(s.azimuth_deg) + "\nelevation_deg = " + num(s.elevation_deg) +
       "\nfov_deg = " + num(s.fov_deg) + "\nmargin = " + num(s.margin) + "\ntarget = " + vec(s.target) + "\n";
  if (s.local_target) t += "local_target = " + vec(*s.local_target) + "\nlocal_margin = " + num(s.local_margin) + "\n";
  t += "\n[image]\nwidth = " + std::to_string(s.width) + "\nheight = " + std::to_string(s.height) +
       "\nexposure = " + num(s.exposure) + "\nbackground = " + vec(s.background) +
       "\nsamples = " + std::to_string(s.pixel_samples) + "\n";
  if (s.medium) {
    const Medium& md = *s.medium;
    t += "\n[medium]\nsigma_s = " + vec(md.sigma_s) + "\nsigma_a = " + vec(md.sigma_a) + "\ng = " + num(md.g) +
         "\nior = " + num(md.ior) + "\nroughness = " + num(md.roughness) + "\nsize_mm = " + num(md.size_mm) + "\n";
  }
  return t;
}

StimulusScene LoadedStimulus::scene() const {
  StimulusScene sc;
  sc.mesh = mesh.get();
  sc.texture = texture ? &*texture : nullptr;
  sc.material = spec.material;
  sc.lighting.preset = spec.lighting;
  sc.lighting.direction = spec.light_direction;
  sc.lighting.environment = environment;
  sc.lighting.shadows = spec.shadows;
  sc.lighting.occlusion = spec.occlusion;
  sc.pixel_samples = spec.pixel_samples;
  const float aspect = float(spec.width) / float(spec.height);
  const Bounds b = compute_bounds(*mesh);
  // The stimulus fills the frame: the mesh's own bounding sphere, not its box's, fits the view.
  if (radius_of_ != mesh.get() || radius_vertices_ != mesh->positions.size()) {
    radius_of_ = mesh.get();
    radius_vertices_ = mesh->positions.size();
    radius_ = bounding_radius(*mesh, b.centre());
  }
  sc.camera = frame_sphere(b.centre(), radius_, aspect, view_direction(spec.azimuth_deg, spec.elevation_deg), spec.margin,
                           spec.fov_deg);
  // The translucent mode's medium (the path-traced reference's: marble without a [medium]) in
  // mesh units at the print size, and the thickness behind each vertex, measured once per mesh.
  static const Medium marble = LUCENT_VALUE(medium_preset("marble"));
  const Medium md = spec.medium.value_or(marble);
  const float extent = std::max({b.extent().x, b.extent().y, b.extent().z, 1e-12f});
  const float per_unit = md.size_mm / extent;
  // Coefficients per mm times mm per unit; the slab's extrapolation distance (mm) over it.
  sc.translucency = {md.sigma_tr() * per_unit, md.g, (md.sigma_s.x + md.sigma_s.y + md.sigma_s.z) / 3.0f * per_unit,
                     md.slab_extrapolation() / per_unit, {md.ior, spec.boundary_roughness.value_or(md.roughness)},
                     spec.back_share};
  if (spec.material.mode == ward::Mode::Translucent) {
    if (thickness_of_ != mesh.get() || !thickness_ || thickness_->size() != mesh->positions.size()) {
      thickness_of_ = mesh.get();
      thickness_.reset();
      if (Result<std::unique_ptr<raytrace::RayScene>> rs = raytrace::RayScene::build(*mesh))
        thickness_ = std::make_shared<const std::vector<float>>(raytrace::vertex_thickness(**rs, *mesh));
    }
    sc.thickness = thickness_.get();
  }
  // Under the environment: the AO of Eq. 1 at each vertex, measured once per mesh (128 directions,
  // one pass of neighbour averaging against the sampling noise).
  if (effects_for(sc.material, sc.lighting, false).has(Effects::Occlusion)) {
    if (occlusion_of_ != mesh.get() || !occlusion_ || occlusion_->size() != mesh->positions.size()) {
      occlusion_of_ = mesh.get();
      occlusion_.reset();
      if (Result<std::unique_ptr<raytrace::RayScene>> rs = raytrace::RayScene::build(*mesh)) {
        Mesh normals_of = *mesh;
        if (!normals_of.has_normals()) compute_smooth_normals(normals_of);
        bake::AoOptions ao;
        ao.samples = 128;
        if (Result<std::vector<float>> v = bake::ambient_occlusion(**rs, normals_of.positions, normals_of.normals, ao))
          occlusion_ = std::make_shared<const std::vector<float>>(raytrace::smooth_over_edges(*mesh, std::move(v).value(), 1));
      }
    }
    sc.occlusion = occlusion_.get();
  }
  // A local view looks at a point of the bounding box instead of its centre (same distance).
  const glm::vec3 shift = b.lo + spec.target * b.extent() - b.centre();
  sc.camera.eye += shift;
  sc.camera.target += shift;
  sc.background = spec.background;
  return sc;
}

Result<LoadedStimulus> load_stimulus_files(const StimulusSpec& spec) {
  LoadedStimulus out;
  out.spec = spec;
  if (spec.mesh) {
    ImportOptions opts;
    opts.flip_inward = spec.flip_inward;
    Result<ImportedMesh> m = import_mesh(*spec.mesh, opts);
    if (!m) return m.error();
    out.mesh = std::make_shared<Mesh>(std::move(m->mesh));
  } else {
    out.mesh = std::make_shared<Mesh>(make_default_scene());
  }
  if (spec.texture) {
    if (!out.mesh->has_uvs())
      return Error::bad_input("stimulus '" + spec.name + "': texture " + spec.texture->string() +
                              " given, but the mesh has no UVs (bake it first: its mesh.glb carries the atlas)");
    Result<Image> t = read_image(*spec.texture);
    if (!t) return t.error();
    out.texture = std::move(t).value();
  }
  if (spec.environment && spec.lighting == LightingPreset::Diffused) {
    Result<Environment> env = load_environment(*spec.environment);
    if (!env) return env.error();
    out.environment = std::make_shared<Environment>(std::move(env).value());
  }
  return out;
}

Status render_stimulus_to_file(StimulusRenderer& renderer, const LoadedStimulus& stim,
                               const std::filesystem::path& out, std::optional<Effects> effects) {
  StimulusScene sc = stim.scene();
  if (effects) sc.effects_override = effects;
  Result<RenderOutput> r = renderer.render(sc, {stim.spec.width, stim.spec.height});
  if (!r) return r.error();
  return write_stimulus_image(out, r->color, stim.spec.exposure);
}

Status write_stimulus_image(const std::filesystem::path& out, const Image& color, float exposure) {
  if (out.extension() == ".exr") return write_image(out, color, PixelFormat::Float32);
  return write_image(out, display_rgb(color, exposure), PixelFormat::UInt8);
}

}  // namespace lucent
