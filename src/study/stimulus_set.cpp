#include "study/stimulus_set.h"
#include "core/platform.h"
#include "core/check.h"
#include "core/hash.h"


#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <future>
#include <mutex>
#include <thread>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

#include "render/stimulus_file.h"
#include "core/atomic_file.h"
#include "core/default_scene.h"
#include "core/sha256.h"
#include "study/stages.h"
#include "core/version.h"
#include "io/detail/toml_fields.h"
#include "io/image_io.h"
#include "io/mesh_import.h"
#include "render/environment.h"
#include "render/gl_context.h"
#include "textures/package.h"

namespace lucent::study {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The stage keys' hash (SHA-256, core/sha256.h), with strings ended by a separator.
struct Hasher {
  Sha256 h;
  Hasher& add(const void* data, size_t n) {
    h.add(data, n);
    return *this;
  }
  Hasher& add(const std::string& s) { return add(s.data(), s.size()).add("\x1f", 1); }
  std::string hex() const { return h.hex(); }
};

// The files' hashes in stage.json and manifest.json: what `sha256sum FILE` prints.
Result<std::string> hash_file(const std::filesystem::path& p) { return sha256_file(p); }

std::string join(const std::vector<double>& v) {
  std::ostringstream o;
  for (double x : v) o << x << ",";
  return o.str();
}

Result<std::vector<std::string>> string_list(const toml_fields::Reader& r, const std::string& key,
                                             std::vector<std::string> fallback, const std::vector<std::string>& allowed) {
  const toml::node* n = r.node(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a || a->empty()) return Error::bad_input(r.where(n, key) + ": expected a list of strings");
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    const auto* s = e.as_string();
    if (!s) return Error::bad_input(r.where(&e, key) + ": expected a string");
    const std::string v = s->get();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const std::string& x : allowed) list += (list.empty() ? "" : ", ") + x;
      return Error::bad_input(r.where(&e, key) + ": '" + v + "' is not one of " + list);
    }
    out.push_back(v);
  }
  return out;
}

// The keys of the four stages: each hashes its parameters and the key of the stage it reads.
struct Keys {
  std::string mesh_hash, bake, textures, exports, renders;
};

Result<Keys> stage_keys(const SetSpec& s, const SetGeometry& g) {
  Keys k;
  if (g.mesh) {
    Result<std::string> h = hash_file(*g.mesh);
    if (!h) return h.error();
    k.mesh_hash = *h;
  } else {
    k.mesh_hash = Hasher().add(std::string("built-in default scene ") + kVersion).hex();
  }
  std::string env_hash = "procedural";
  if (s.environment) {
    Result<std::string> h = hash_file(*s.environment);
    if (!h) return h.error();
    env_hash = *h;
  }
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", v);
    return std::string(b);
  };
  Hasher bake_hash = Hasher().add("bake").add(kVersion).add(k.mesh_hash).add(num(s.bake_resolution)).add(num(s.bake_samples))
                        .add(num(double(s.seed))).add(std::string(1, g.up));
  // The sigma the bake uses (a float); off: the hash of the bake before the denoiser.
  if (s.bake_denoise > 0) bake_hash.add("denoise").add(num(double(float(s.bake_denoise))));
  bake_hash.add(s.bake_footprint ? "footprint" : "point");
  k.bake = bake_hash.hex();
  k.textures = Hasher().add("textures").add(k.bake).add(join(s.thresholds)).add(join(s.gammas)).add(env_hash)
                   .add(num(s.selection_size)).add(num(s.selection_spp)).add(textures::ao_encoding_name(s.ao_encoding)).hex();
  std::string fmts;
  for (print::Format f : s.formats) fmts += std::to_string(int(f));
  std::string make;
  for (const std::string& m : s.make) make += m + ",";
  k.exports = Hasher().add("export").add(k.textures).add(make).add(fmts).add(num(g.size_mm)).add(num(s.min_wall_mm))
                  .add(s.force_export ? "force" : "").hex();
  std::string lights, areas;
  for (LightingPreset p : s.lightings) lights += std::string(preset_name(p)) + ",";
  for (const std::string& a : s.areas) areas += a + ",";
  k.renders = Hasher().add("renders").add(k.textures).add(make).add(lights).add(areas).add(num(s.width))
                  .add(num(s.height)).add(s.mode).add(env_hash).add(num(g.local_azimuth)).add(num(g.local_elevation))
                  .add(num(g.local_margin)).add(num(g.local_target.x)).add(num(g.local_target.y)).add(num(g.local_target.z))
                  .hex();
  return k;
}

// A stage is up to date when its folder holds a stage.json with the same key.
bool up_to_date(const std::filesystem::path& dir, const std::string& key, std::string& why) {
  std::ifstream in(dir / "stage.json");
  if (!in) {
    why = "not built yet";
    return false;
  }
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("key")) {
    why = "stage.json unreadable";
    return false;
  }
  if (j["key"].get<std::string>() != key) {
    why = "inputs or parameters changed";
    return false;
  }
  return true;
}

Status write_stage_json(const std::filesystem::path& dir, const std::string& stage, const std::string& key, double seconds) {
  nlohmann::json j = {{"stage", stage}, {"key", key}, {"seconds", seconds}, {"lucent", kVersion}};
  nlohmann::json files = nlohmann::json::object();
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      Result<std::string> h = hash_file(e.path());
      if (h) files[std::filesystem::relative(e.path(), dir).generic_string()] = *h;
    }
  j["outputs"] = files;
  return write_text_file(dir / "stage.json", j.dump(2) + "\n");
}

nlohmann::json stage_outputs(const std::filesystem::path& dir) {
  std::ifstream in(dir / "stage.json");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return !j.is_discarded() && j.contains("outputs") ? j["outputs"] : nlohmann::json::object();
}

Image thumbnail(const Image& im, int w) {
  const int h = std::max(1, int(std::lround(double(im.height) * w / im.width)));
  Image out(w, h, 3, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int sx = std::min(im.width - 1, x * im.width / w), sy = std::min(im.height - 1, y * im.height / h);
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = im.at(sx, sy, std::min(c, im.channels - 1));
    }
  return out;
}

void paste(Image& dst, const Image& src, int ox, int oy) {
  for (int y = 0; y < src.height && oy + y < dst.height; ++y)
    for (int x = 0; x < src.width && ox + x < dst.width; ++x)
      for (int c = 0; c < 3; ++c) dst.at(ox + x, oy + y, c) = src.at(x, y, c);
}

}  // namespace

std::filesystem::path default_build_dir(const SetSpec& set) { return set.file.parent_path() / "build" / set.name; }

Result<SetSpec> load_set(const std::filesystem::path& file, const std::optional<std::filesystem::path>& mesh_root,
                         const std::optional<std::filesystem::path>& env_root) {
  Result<toml::table> parsed = toml_fields::parse_file(file.string());
  if (!parsed) return parsed.error();
  const toml_fields::Reader r(file.string(), *parsed);
  for (auto [table, keys] : std::initializer_list<std::pair<const char*, std::set<std::string>>>{
           {"", {"set", "bake", "textures", "export", "renders", "geometry"}},
           {"set", {"name"}},
           {"bake", {"resolution", "samples", "seed", "denoise", "sampling"}},
           {"textures", {"thresholds", "gammas", "environment", "size", "spp", "make", "ao_encoding"}},
           {"export", {"formats", "min_wall_mm", "force"}},
           {"renders", {"lighting", "areas", "width", "height", "mode"}}})
    if (Status s = r.only_keys(table, keys); !s) return s.error();
  SetSpec s;
  s.file = file;
  const std::filesystem::path base = file.parent_path();
#define SET_TRY(var, expr)      \
  auto var##_r = (expr);        \
  if (!var##_r) return var##_r.error(); \
  auto var = std::move(var##_r).value()
  SET_TRY(name, r.string("set.name", file.stem().string()));
  s.name = name;
  SET_TRY(res, r.integer("bake.resolution", s.bake_resolution, 16, 16384));
  SET_TRY(samples, r.integer("bake.samples", s.bake_samples, 1, 1 << 20));
  SET_TRY(seed, r.integer("bake.seed", 1, 0, 1L << 62));
  s.bake_resolution = int(res);
  s.bake_samples = int(samples);
  SET_TRY(denoise, r.number("bake.denoise", s.bake_denoise, 0.0, 8.0));
  s.bake_denoise = denoise;
  SET_TRY(sampling, r.string("bake.sampling", s.bake_footprint ? "footprint" : "point"));
  if (sampling != "footprint" && sampling != "point")
    return Error::bad_input(r.where(r.node("bake.sampling"), "bake.sampling") + ": must be \"footprint\" or \"point\", not \"" +
                            sampling + "\"");
  s.bake_footprint = sampling == "footprint";
  SET_TRY(encoding_name, r.string("textures.ao_encoding", textures::ao_encoding_name(s.ao_encoding)));
  Result<textures::AoEncoding> encoding = textures::parse_ao_encoding(encoding_name);
  if (!encoding) return Error::bad_input(r.where(r.node("textures.ao_encoding"), "textures.ao_encoding") + ": " + encoding.error().message);
  s.ao_encoding = *encoding;
  s.seed = uint64_t(seed);
  SET_TRY(th, r.numbers("textures.thresholds", s.thresholds, 0, 1, 255));
  SET_TRY(ga, r.numbers("textures.gammas", s.gammas, 0, 1e-3, 1e3));
  s.thresholds = th;
  s.gammas = ga;
  SET_TRY(env, r.string("textures.environment", ""));
  if (!env.empty())
    s.environment = std::filesystem::path(env).is_absolute() ? std::filesystem::path(env) : (env_root ? *env_root : base) / env;
  SET_TRY(size, r.integer("textures.size", s.selection_size, 64, 8192));
  SET_TRY(spp, r.integer("textures.spp", s.selection_spp, 1, 65536));
  s.selection_size = int(size);
  s.selection_spp = int(spp);
  // The paper's filter bank must fit the selection render: refused here, before anything is built.
  if (Status fits = textures::SubbandAnalyzer::check(s.selection_size, s.selection_size, {}); !fits)
    return Error::bad_input(r.where(r.node("textures.size"), "textures.size") + ": " + fits.error().message);
  SET_TRY(make, string_list(r, "textures.make", s.make, {"none", "texture1", "texture2"}));
  s.make = make;
  SET_TRY(formats, string_list(r, "export.formats", {"obj", "wrl", "3mf", "glb"}, {"obj", "wrl", "3mf", "glb", "all"}));
  std::string flist;
  for (const std::string& f : formats) flist += (flist.empty() ? "" : ",") + f;
  s.formats = LUCENT_VALUE(print::parse_formats(flist));
  SET_TRY(wall, r.number("export.min_wall_mm", s.min_wall_mm, 0.0, 100.0));
  s.min_wall_mm = wall;
  SET_TRY(force, r.boolean("export.force", false));
  s.force_export = force;
  SET_TRY(lights, string_list(r, "renders.lighting", lighting_preset_names(true), lighting_preset_names(true)));
  s.lightings.clear();
  for (const std::string& l : lights) s.lightings.push_back(LUCENT_VALUE(parse_preset(l)));
  SET_TRY(areas, string_list(r, "renders.areas", s.areas, {"whole", "local"}));
  s.areas = areas;
  SET_TRY(w, r.integer("renders.width", s.width, 16, 8192));
  SET_TRY(h, r.integer("renders.height", s.height, 16, 8192));
  s.width = int(w);
  s.height = int(h);
  SET_TRY(mode, r.choice("renders.mode", s.mode, {"opaque", "reversed", "translucent"}));
  s.mode = mode;
  // Geometries: [[geometry]] tables.
  const toml::node* gn = r.node("geometry");
  if (!gn || !gn->as_array() || gn->as_array()->empty())
    return Error::bad_input(file.string() + ": the set names no [[geometry]]");
  for (size_t i = 0; i < gn->as_array()->size(); ++i) {
    const std::string p = "geometry[" + std::to_string(i) + "]";
    if (Status st = r.only_keys(p, {"name", "mesh", "size_mm", "up", "local"}); !st) return st.error();
    if (Status st = r.only_keys(p + ".local", {"azimuth_deg", "elevation_deg", "margin", "target"}); !st) return st.error();
    SetGeometry g;
    SET_TRY(gname, r.string(p + ".name", ""));
    if (gname.empty()) return Error::bad_input(r.where(r.node(p), p) + ": every geometry needs a name");
    for (const SetGeometry& other : s.geometries)
      if (other.name == gname) return Error::bad_input(r.where(r.node(p + ".name"), p + ".name") + ": '" + gname + "' is used twice");
    g.name = gname;
    SET_TRY(mesh, r.string(p + ".mesh", ""));
    if (!mesh.empty()) {
      const std::filesystem::path m(mesh);
      g.mesh = m.is_absolute() ? m : (mesh_root ? *mesh_root / m : base / m);
    }
    SET_TRY(mm, r.number(p + ".size_mm", g.size_mm, 1.0, 1e4));
    g.size_mm = mm;
    SET_TRY(up, r.choice(p + ".up", "y", {"y", "z"}));
    g.up = up[0];
    SET_TRY(az, r.number(p + ".local.azimuth_deg", g.local_azimuth, -360, 360));
    SET_TRY(el, r.number(p + ".local.elevation_deg", g.local_elevation, -89, 89));
    SET_TRY(margin, r.number(p + ".local.margin", g.local_margin, 0.1, 10));
    SET_TRY(target, r.numbers(p + ".local.target", {0.5, 0.5, 0.5}, 3, -1, 2));
    g.local_azimuth = float(az);
    g.local_elevation = float(el);
    g.local_margin = float(margin);
    g.local_target = {float(target[0]), float(target[1]), float(target[2])};
    s.geometries.push_back(g);
  }
#undef SET_TRY
  return s;
}

std::vector<GeometryStatus> set_status(const SetSpec& set, const std::filesystem::path& build_dir) {
  std::vector<GeometryStatus> out;
  for (const SetGeometry& g : set.geometries) {
    GeometryStatus gs;
    gs.name = g.name;
    Result<Keys> k = stage_keys(set, g);
    if (!k) {
      gs.error = k.error().message;
      out.push_back(gs);
      continue;
    }
    bool upstream_stale = false;
    for (auto [stage, key] : {std::pair<std::string, std::string>{"bake", k->bake}, {"textures", k->textures},
                              {"export", k->exports}, {"renders", k->renders}}) {
      StageStatus st{stage, key, false, ""};
      st.up_to_date = up_to_date(build_dir / g.name / stage, key, st.why);
      if (!st.up_to_date && upstream_stale && st.why == "inputs or parameters changed") st.why = "an earlier stage changed";
      upstream_stale = upstream_stale || !st.up_to_date;
      gs.stages.push_back(st);
    }
    out.push_back(gs);
  }
  return out;
}

BuildSummary build_set(const SetSpec& set, const std::filesystem::path& build_dir, const BuildControl& control) {
  const auto cancelled = [&] { return control.cancel && control.cancel->load(); };
  BuildSummary sum;
  const auto t_start = Clock::now();
  const double cpu0 = platform::process_cpu_seconds();
  if (Status s = ensure_directory(build_dir); !s) {
    sum.failures.push_back(s.error().message);
    sum.exit_code = s.error().exit_code();
    return sum;
  }
  std::unique_ptr<GlContext> gl;  // made on the first render stage that runs
  std::unique_ptr<StimulusRenderer> renderer;
  // Version 2: every hash (stage keys, files, the set file) is SHA-256; version 1 had FNV-1a.
  nlohmann::json manifest = {{"manifest_version", 2}, {"hash", "sha256"}, {"set", set.name},
                             {"set_file", set.file.filename().string()}, {"lucent", kVersion}};
  if (Result<std::string> h = hash_file(set.file); h) manifest["set_hash"] = *h;
  {
    std::vector<std::string> lights, formats;
    for (LightingPreset p : set.lightings) lights.push_back(preset_name(p));
    for (print::Format f : set.formats)
      formats.push_back(f == print::Format::Obj ? "obj" : f == print::Format::Wrl ? "wrl" : f == print::Format::ThreeMf ? "3mf" : "glb");
    manifest["parameters"] = {
        {"bake", {{"resolution", set.bake_resolution}, {"samples", set.bake_samples}, {"seed", set.seed},
                  {"denoise", set.bake_denoise}, {"sampling", set.bake_footprint ? "footprint" : "point"}}},
        {"textures", {{"thresholds", set.thresholds}, {"gammas", set.gammas}, {"size", set.selection_size},
                      {"spp", set.selection_spp}, {"make", set.make}, {"ao_encoding", textures::ao_encoding_name(set.ao_encoding)},
                      {"environment", set.environment ? set.environment->filename().string() : "procedural"}}},
        {"export", {{"formats", formats}, {"min_wall_mm", set.min_wall_mm}, {"force", set.force_export}}},
        {"renders", {{"lighting", lights}, {"areas", set.areas}, {"width", set.width}, {"height", set.height},
                     {"mode", set.mode}}}};
  }
  manifest["geometries"] = nlohmann::json::array();
  const size_t ng = set.geometries.size();
  // Two lanes: a worker thread runs each geometry's CPU stages (bake, textures, export) in order,
  // while this thread, which holds the GL context, renders the geometry before it: the serial
  // phases of one overlap the other's.
  std::mutex sum_mutex;
  // One line to the caller's log (the caller holds sum_mutex, so lines never interleave).
  auto log = [&](const char* fmt, auto... args) {
    if (!control.log) return;
    char line[512];
    std::snprintf(line, sizeof line, fmt, args...);
    control.log(line);
  };
  struct GeoRun {
    nlohmann::json gj;
    bool render = false;  // the CPU stages succeeded
    std::string renders_key;
  };
  std::vector<GeoRun> runs(ng);
  std::vector<std::promise<void>> cpu_done(ng);
  // A stage of geometry gi that failed (or was cancelled): printed, counted, and in the manifest.
  auto record_failure = [&](size_t gi, const std::string& stage, const Error& e) {
    const std::string& gname = set.geometries[gi].name;
    std::lock_guard<std::mutex> lock(sum_mutex);
    log("  [%zu/%zu %s] %s FAILED: %s", gi + 1, ng, gname.c_str(), stage.c_str(), e.message.c_str());
    sum.failures.push_back(gname + ": " + stage + ": " + e.message);
    if (sum.exit_code == 0) sum.exit_code = e.exit_code();
    runs[gi].gj["error"] = stage + ": " + e.message;
  };
  auto geometry_cpu = [&](size_t gi) {
    const SetGeometry& g = set.geometries[gi];
    nlohmann::json& gj = runs[gi].gj;
    gj = {{"name", g.name}, {"mesh", g.mesh ? g.mesh->filename().string() : "built-in default scene"},
                         {"size_mm", g.size_mm}, {"up", std::string(1, g.up)},
                         {"local", {{"azimuth_deg", g.local_azimuth}, {"elevation_deg", g.local_elevation},
                                    {"margin", g.local_margin}, {"target", {g.local_target.x, g.local_target.y, g.local_target.z}}}}};
    const std::filesystem::path gdir = build_dir / g.name;
    Result<Keys> keys = stage_keys(set, g);
    if (!keys) {
      record_failure(gi, "input", keys.error());
      return;
    }
    runs[gi].renders_key = keys->renders;
    gj["mesh_hash"] = keys->mesh_hash;
    if (set.environment) gj["environment"] = set.environment->filename().string();
    gj["stages"] = nlohmann::json::object();
    // Runs one stage unless its output is up to date; writes it whole or not at all.
    int stage_index = 0;  // of the three CPU stages; the renders are the fourth quarter
    auto show = [&](const char* phase, double f) {
      if (control.phase) control.phase(phase, f);
      if (control.progress)
        control.progress(g.name + ": " + phase, (double(gi) + (stage_index - 1 + std::clamp(f, 0.0, 1.0)) / 4.0) / double(ng));
    };
    auto stage = [&](const std::string& name, const std::string& key, const std::function<Status(const std::filesystem::path&)>& run) {
      const std::filesystem::path dir = gdir / name;
      ++stage_index;
      if (cancelled()) {
        record_failure(gi, name, Error::runtime("cancelled"));
        return false;
      }
      std::string why;
      if (up_to_date(dir, key, why)) {
        std::lock_guard<std::mutex> lock(sum_mutex);
        log("  [%zu/%zu %s] %-8s up to date", gi + 1, ng, g.name.c_str(), name.c_str());
        ++sum.cached;
        gj["stages"][name] = {{"key", key}, {"status", "up to date"}, {"outputs", stage_outputs(dir)}};
        return true;
      }
      {
        std::lock_guard<std::mutex> lock(sum_mutex);
        log("  [%zu/%zu %s] %-8s building (%s)", gi + 1, ng, g.name.c_str(), name.c_str(), why.c_str());
      }
      const auto t0 = Clock::now();
      Result<StagedFolder> staged = StagedFolder::begin(dir, true);
      if (!staged) {
        record_failure(gi, name, staged.error());
        return false;
      }
      Status st = run(staged->dir());
      if (st) st = write_stage_json(staged->dir(), name, key, since(t0));
      if (!st) st = staged->named(st.error());
      else st = staged->commit();
      if (!st) {
        record_failure(gi, name, st.error());
        return false;
      }
      std::lock_guard<std::mutex> lock(sum_mutex);
      ++sum.built;
      log("  [%zu/%zu %s] %-8s built in %.2f s", gi + 1, ng, g.name.c_str(), name.c_str(), since(t0));
      gj["stages"][name] = {{"key", key}, {"status", "built"}, {"seconds", since(t0)}, {"outputs", stage_outputs(dir)}};
      return true;
    };
    const StageControl stage_control{show, control.cancel};
    const bool baked = stage("bake", keys->bake, [&](const std::filesystem::path& dir) -> Status {
      const MeshSource source{g.mesh, g.up, std::nullopt};
      Result<LoadedMesh> mesh = load_mesh(source);
      if (!mesh) return mesh.error();
      bake::BakeOptions bo;
      bo.resolution = set.bake_resolution;
      bo.samples = set.bake_samples;
      bo.denoise = float(set.bake_denoise);
      bo.footprint = set.bake_footprint;
      bo.seed = set.seed;
      Result<bake::BakeResult> b = bake_stage(std::move(mesh->mesh), bo, dir, source.name(), stage_control);
      return b ? Status{} : Status(b.error());
    });
    if (!baked) return;
    const bool textured = stage("textures", keys->textures, [&](const std::filesystem::path& dir) -> Status {
      Result<textures::SelectionInput> in = textures::load_selection_input(gdir / "bake", std::nullopt);
      if (!in) return in.error();
      Image env_image;
      std::string env_source = "procedural (built-in)";
      if (set.environment) {
        Result<Image> e = read_image(*set.environment);
        if (!e) return e.error();
        env_image = std::move(e).value();
        env_source = set.environment->filename().string();
      } else {
        env_image = procedural_environment_image();
      }
      Result<textures::EnvironmentSampler> env = textures::EnvironmentSampler::make(env_image, env_source);
      if (!env) return env.error();
      textures::SelectionOptions o;
      o.grid = textures::make_grid(set.thresholds, set.gammas);
      o.render.width = o.render.height = set.selection_size;
      o.render.spp = set.selection_spp;
      o.ao_encoding = set.ao_encoding;
      o.render.seed = set.seed;
      in->mesh_source = g.name;
      const textures::PackageInfo info{g.name, in->ao_source, env_source, set.thresholds, set.gammas, ""};
      Result<textures::SelectionResult> r = textures_stage(*in, o, *env, info, dir, stage_control);
      return r ? Status{} : Status(r.error());
    });
    if (!textured) return;
    // The texture file of each kind of sample; "none" prints white (the printer's body).
    auto texture_of = [&](const std::string& kind) -> std::optional<std::filesystem::path> {
      if (kind == "none") return std::nullopt;
      return gdir / "textures" / (kind + ".png");
    };
    runs[gi].render = stage("export", keys->exports, [&](const std::filesystem::path& dir) -> Status {
      print::ExportOptions eo;
      eo.formats = set.formats;
      eo.size_mm = g.size_mm;
      eo.preflight.min_wall_mm = set.min_wall_mm;
      eo.force = set.force_export;
      for (const std::string& kind : set.make) {
        std::filesystem::path tex;
        if (auto t = texture_of(kind)) {
          tex = *t;
        } else {
          Result<Image> ao = read_image(gdir / "bake" / "ao.png");
          if (!ao) return ao.error();
          tex = dir / ".white.png";
          if (Status st = write_image(tex, Image(ao->width, ao->height, 3, 1.0f)); !st) return st;
        }
        Result<print::ExportInput> in = print::load_export_input(gdir / "bake", tex);
        if (!in) return in.error();
        eo.name = g.name + "_" + kind;
        Result<print::ExportResult> r = print::export_package(*in, eo, dir);
        if (!r) return r.error();
      }
      std::error_code ec;
      std::filesystem::remove(dir / ".white.png", ec);
      return {};
    });
  };
  // The renders of geometry gi, on this thread (the GL context's).
  auto geometry_renders = [&](size_t gi) {
    if (!runs[gi].render) return;
    const SetGeometry& g = set.geometries[gi];
    nlohmann::json& gj = runs[gi].gj;
    const std::filesystem::path gdir = build_dir / g.name;
    auto texture_of = [&](const std::string& kind) -> std::optional<std::filesystem::path> {
      if (kind == "none") return std::nullopt;
      return gdir / "textures" / (kind + ".png");
    };
    const std::string name = "renders", key = runs[gi].renders_key;
    const std::filesystem::path dir0 = gdir / name;
    if (control.progress) control.progress(g.name + ": renders", (double(gi) + 0.75) / double(ng));
    if (cancelled()) {
      record_failure(gi, name, Error::runtime("cancelled"));
      return;
    }
    std::string why;
    if (up_to_date(dir0, key, why)) {
      std::lock_guard<std::mutex> lock(sum_mutex);
      log("  [%zu/%zu %s] %-8s up to date", gi + 1, ng, g.name.c_str(), name.c_str());
      ++sum.cached;
      gj["stages"][name] = {{"key", key}, {"status", "up to date"}, {"outputs", stage_outputs(dir0)}};
      return;
    }
    {
      std::lock_guard<std::mutex> lock(sum_mutex);
      log("  [%zu/%zu %s] %-8s building (%s)", gi + 1, ng, g.name.c_str(), name.c_str(), why.c_str());
    }
    const auto t0 = Clock::now();
    auto render_all = [&](const std::filesystem::path& dir) -> Status {
      if (!gl) {
        Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
        if (!ctx) return ctx.error();
        gl = std::move(ctx).value();
        renderer = std::make_unique<StimulusRenderer>();
      }
      for (const std::string& kind : set.make) {
        // Mesh, texture and environment loaded once per texture kind; lighting and camera vary.
        StimulusSpec base;
        base.mesh = gdir / "bake" / "mesh.glb";
        base.texture = texture_of(kind);
        base.environment = set.environment;
        Result<LoadedStimulus> loaded = load_stimulus_files(base);
        if (!loaded) return loaded.error();
        LoadedStimulus stim = std::move(loaded).value();
        if (kind == set.make.front() &&
            std::find(set.areas.begin(), set.areas.end(), "local") != set.areas.end()) {
          // Where the local view looks, marked on the whole view (an on-screen session shows the
          // whole object with the area marked): the local target projected by the whole view's
          // camera, the ring's radius the local view's share of the whole view's height.
          StimulusSpec whole = base;
          whole.width = set.width;
          whole.height = set.height;
          stim.spec = whole;
          const StimulusScene sc = stim.scene();
          const Bounds bb = compute_bounds(*stim.mesh);
          const glm::vec3 p = bb.lo + g.local_target * bb.extent();
          const glm::vec4 clip = sc.camera.projection(float(whole.width) / float(whole.height)) * sc.camera.view() * glm::vec4(p, 1.0f);
          const float u = 0.5f * (clip.x / clip.w + 1.0f), v = 0.5f * (1.0f - clip.y / clip.w);
          const float radius = 0.5f * g.local_margin / whole.margin;
          const nlohmann::json mark = {{"u", u}, {"v", v}, {"radius", radius},
                                       {"about", "the local area on the whole renders: u, v and radius as fractions of the "
                                                 "image's width, height (from the top) and height"}};
          if (Status st = write_text_file(dir / "local_mark.json", mark.dump(2) + "\n"); !st) return st;
        }
        for (LightingPreset light : set.lightings)
          for (const std::string& area : set.areas) {
            StimulusSpec spec = base;
            spec.name = kind + "_" + preset_name(light) + "_" + area;
            spec.lighting = light;
            ward::parse_mode(set.mode, spec.material.mode);
            spec.width = set.width;
            spec.height = set.height;
            if (area == "local") {
              spec.azimuth_deg = g.local_azimuth;
              spec.elevation_deg = g.local_elevation;
              spec.margin = g.local_margin;
              spec.target = g.local_target;
            }
            stim.spec = spec;
            if (Status st = render_stimulus_to_file(*renderer, stim, dir / (spec.name + ".png")); !st) return st;
          }
      }
      return {};
    };
    Result<StagedFolder> staged = StagedFolder::begin(dir0, true);
    Status st = staged ? render_all(staged->dir()) : Status(staged.error());
    if (st) st = write_stage_json(staged->dir(), name, key, since(t0));
    if (!st) st = staged ? Status(staged->named(st.error())) : st;
    else st = staged->commit();
    if (!st) {
      record_failure(gi, name, st.error());
      return;
    }
    std::lock_guard<std::mutex> lock(sum_mutex);
    ++sum.built;
    log("  [%zu/%zu %s] %-8s built in %.2f s", gi + 1, ng, g.name.c_str(), name.c_str(), since(t0));
    gj["stages"][name] = {{"key", key}, {"status", "built"}, {"seconds", since(t0)}, {"outputs", stage_outputs(dir0)}};
  };
  std::thread cpu_lane([&] {
    for (size_t gi = 0; gi < ng; ++gi) {
      geometry_cpu(gi);
      cpu_done[gi].set_value();
    }
  });
  for (size_t gi = 0; gi < ng; ++gi) {
    cpu_done[gi].get_future().wait();
    geometry_renders(gi);
  }
  cpu_lane.join();
  for (GeoRun& r : runs) manifest["geometries"].push_back(r.gj);

  // The overview: a row per geometry (AO, texture 1, texture 2, and the diffused whole renders).
  const int tw = 200, label = 22;
  std::vector<std::vector<std::pair<std::string, std::filesystem::path>>> rows;
  for (const SetGeometry& g : set.geometries) {
    std::vector<std::pair<std::string, std::filesystem::path>> row{{g.name + ": AO", build_dir / g.name / "bake/ao.png"},
                                                                    {"texture 1", build_dir / g.name / "textures/texture1.png"},
                                                                    {"texture 2", build_dir / g.name / "textures/texture2.png"}};
    for (const std::string& kind : set.make)
      row.push_back({kind + ", diffused", build_dir / g.name / "renders" / (kind + "_diffused_whole.png")});
    rows.push_back(row);
  }
  size_t cols = 0;
  for (const auto& r : rows) cols = std::max(cols, r.size());
  Image overview(int(cols) * (tw + 8) + 8, int(rows.size()) * (tw + label + 8) + 8, 3, 0.1f);
  std::ostringstream html;
  html << "<!doctype html><meta charset=utf-8><title>" << set.name << "</title><style>body{font-family:sans-serif;"
       << "background:#222;color:#eee}img{max-width:240px;margin:4px;background:#000}figure{display:inline-block;margin:4px}"
       << "</style><h1>Stimulus set " << set.name << "</h1><p>Lucent " << kVersion << ". <img src=overview.png style="
       << "max-width:100%></p>";
  for (size_t r = 0; r < rows.size(); ++r) {
    const SetGeometry& g = set.geometries[r];
    html << "<h2>" << g.name << "</h2>";
    for (size_t c = 0; c < rows[r].size(); ++c) {
      Result<Image> im = read_image(rows[r][c].second);
      const int ox = 8 + int(c) * (tw + 8), oy = 8 + int(r) * (tw + label + 8);
      if (im) paste(overview, thumbnail(*im, tw), ox, oy + label);
      (void)draw_text(overview, ox, oy + 16, rows[r][c].first, 13, 1, 1, 1);
    }
    const std::filesystem::path gdir = build_dir / g.name;
    html << "<figure><img src='" << g.name << "/textures/contact_sheet.png' style='max-width:900px'><figcaption>"
         << "candidates</figcaption></figure><br>";
    std::error_code ec;
    if (std::filesystem::is_directory(gdir / "renders", ec))
      for (const auto& e : std::filesystem::directory_iterator(gdir / "renders"))
        if (e.path().extension() == ".png")
          html << "<figure><img src='" << g.name << "/renders/" << e.path().filename().string() << "'><figcaption>"
               << e.path().stem().string() << "</figcaption></figure>";
  }
  // The summary files are failures of the build when they cannot be written (a full disk).
  auto summary_failure = [&](const Status& st) {
    if (st) return;
    sum.failures.push_back(st.error().message);
    if (sum.exit_code == 0) sum.exit_code = st.error().exit_code();
  };
  html << "</html>\n";
  summary_failure(write_image(build_dir / "overview.png", overview));
  summary_failure(write_text_file(build_dir / "index.html", html.str()));

  const double cpu = platform::process_cpu_seconds() - cpu0;
  sum.seconds = since(t_start);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  sum.cpu_utilisation = sum.seconds > 0 ? cpu / (sum.seconds * cores) : 0;
  manifest["seconds"] = sum.seconds;
  manifest["cpu_seconds"] = cpu;
  manifest["cores"] = cores;
  manifest["cpu_utilisation"] = sum.cpu_utilisation;
  manifest["built_stages"] = sum.built;
  manifest["up_to_date_stages"] = sum.cached;
  manifest["failures"] = sum.failures;
  summary_failure(write_text_file(build_dir / "manifest.json", manifest.dump(2) + "\n"));
  return sum;
}

}  // namespace lucent::study
