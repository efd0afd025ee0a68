#include "app/cli.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "app/scene_input.h"
#include "bake/baker.h"
#include "core/check.h"
#include "core/version.h"

namespace lucent::cli {

std::optional<std::string> Args::value(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::value_or(const std::string& name, const std::string& fallback) const {
  return value(name).value_or(fallback);
}

namespace {
Result<long> parse_integer(const std::string& name, const std::optional<std::string>& v, long fallback, long lo, long hi);
Result<double> parse_number(const std::string& name, const std::optional<std::string>& v, double fallback, double lo, double hi);
}  // namespace

const std::string& Args::default_of(const std::string& name) const {
  LUCENT_CHECK(options_ != nullptr);
  for (const Option& o : *options_)
    if (o.name == name) {
      LUCENT_CHECK(!o.default_value.empty());
      return o.default_value;
    }
  ::lucent::detail::check_failed(__FILE__, __LINE__, "--" + name + " is not in the command's option table");
}

std::string Args::text(const std::string& name) const { return value(name).value_or(default_of(name)); }

Result<long> Args::integer(const std::string& name, long lo, long hi) const {
  const Result<long> d = parse_integer(name, default_of(name), 0, lo, hi);
  LUCENT_CHECK(d.ok());  // the documented default is a whole number in range
  return parse_integer(name, value(name), *d, lo, hi);
}

Result<double> Args::number(const std::string& name, double lo, double hi) const {
  const Result<double> d = parse_number(name, default_of(name), 0, lo, hi);
  LUCENT_CHECK(d.ok());
  return parse_number(name, value(name), *d, lo, hi);
}

Result<long> Args::integer(const std::string& name, long fallback, long lo, long hi) const {
  return parse_integer(name, value(name), fallback, lo, hi);
}

Result<double> Args::number(const std::string& name, double fallback, double lo, double hi) const {
  return parse_number(name, value(name), fallback, lo, hi);
}

namespace {
Result<long> parse_integer(const std::string& name, const std::optional<std::string>& v, long fallback, long lo, long hi) {
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno == ERANGE)
    return Error::bad_input("--" + name + ": '" + *v + "' is not a whole number");
  if (x < lo || x > hi)
    return Error::bad_input("--" + name + ": " + *v + " is out of range (" + std::to_string(lo) + " to " +
                            std::to_string(hi) + ")");
  return x;
}

Result<double> parse_number(const std::string& name, const std::optional<std::string>& v, double fallback, double lo, double hi) {
  if (!v) return fallback;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || !(x == x)) return Error::bad_input("--" + name + ": '" + *v + "' is not a number");
  if (x < lo || x > hi)
    return Error::bad_input("--" + name + ": " + *v + " is out of range (" + std::to_string(lo) + " to " +
                            std::to_string(hi) + ")");
  return x;
}

}  // namespace

int report(const Error& error) {
  std::cerr << "lucent: " << (error.kind == Error::Kind::BadInput ? "error: " : "failed: ") << error.message
            << (error.setting.empty() ? "" : " (--" + error.setting + ")") << "\n";
  return error.exit_code();
}

namespace {

// The bake that the application, `lucent textures` (when it bakes first) and `lucent bench app`
// make by default: quicker than `lucent bake`'s, enough for choosing textures.
const std::string kQuickBakeRes = "1024", kQuickBakeSamples = "128";

std::vector<Option> with_stimulus_options(std::vector<Option> first) {
  for (Option& o : stimulus_options()) first.push_back(std::move(o));
  return first;
}

void print_overview(std::ostream& os) {
  os << "Lucent " << kVersion << ": stimuli, print textures and rating sessions for translucency research\n\n"
     << "usage: lucent <command> [options]\n       lucent <command> --help\n       lucent --version\n\n"
     << "commands:\n";
  for (const Command& c : commands()) {
    os << "  " << c.name << std::string(c.name.size() < 10 ? 10 - c.name.size() : 1, ' ') << c.summary << "\n";
  }
}

void print_help(const Command& c) {
  std::cout << "usage: " << c.usage << "\n\n" << c.description << "\n";
  if (!c.options.empty()) {
    std::cout << "\noptions:\n";
    for (const Option& o : c.options) {
      std::string left = "--" + o.name + (o.value_name.empty() ? "" : " " + o.value_name);
      std::cout << "  " << left << std::string(left.size() < 24 ? 24 - left.size() : 1, ' ') << o.help;
      if (!o.default_value.empty()) std::cout << " (default " << o.default_value << ")";
      std::cout << "\n";
    }
  }
  std::cout << "  --help                  show this help\n";
}

std::string valid_names() {
  std::string s;
  for (const Command& c : commands()) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

}  // namespace

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
}  // namespace

const std::vector<Command>& commands() {
  const bake::BakeOptions bake_defaults;
  static const std::vector<Command> list = {
      {"app", "the application: one window for stimulus, bake and textures, export, sessions, results",
       "lucent app [--out DIR] [--mesh MESH] [--set SET.toml] [--protocol P] [--db DB] [--participant ID]",
       "One window with five workspaces (F1-F5): Stimulus (the translucency shader on the current bake,\n"
       "M mode, L lighting, N texture, Q/A W/S E/D rho_d rho_s alpha, arrows or mouse: orbit; every\n"
       "parameter of `lucent view` as a slider), Bake & textures (B bake, T the 28 candidates and texture\n"
       "1/2, U builds a stimulus set, C cancel; the AO texture, the contact sheet, the set's overview),\n"
       "Export (E pre-flight and packages of texture 1 and 2; the problem places marked on the model),\n"
       "Sessions (S starts the participant's window), Results (R Tables 1-4 and a box plot). Closing\n"
       "during a session or a job asks first (Y / N).\n"
       "Long work runs off the UI thread; outputs go to --out whole or not at all. P saves a screenshot\n"
       "of the window to DIR/screenshots. `lucent` with no arguments opens it when a display is there.",
       {{"out", "DIR", "working folder", "results/app"},
        {"mesh", "FILE", "mesh to bake (empty: the default scene)", ""},
        {"set", "FILE", "stimulus set to build (U in Bake & textures)", "stimuli/default.toml"},
        {"export-mm", "MM", "longest side of the exported print", "100"},
        {"bake-res", "N", "AO resolution", kQuickBakeRes},
        {"bake-samples", "N", "AO samples", kQuickBakeSamples},
        {"protocol", "FILE", "session protocol", "protocols/printed-texture-study.toml"},
        {"db", "DB", "session database", "DIR/sessions.db"},
        {"participant", "ID", "participant of the next session", "p01"},
        {"frames", "N", "quit after N frames (0: run until closed)", "0"}},
       0, 0, run_app},
      {"demo", "run the whole pipeline on the built-in default scene",
       "lucent demo [--out DIR] [--width W] [--height H]",
       "Runs every stage Lucent has on the built-in default scene (a finned object with thin parts\n"
       "and deep crevices) and writes the results to DIR: the mesh report (info.json, info.txt), an\n"
       "AO bake (bake/: ao.png, ao.exr, mesh.glb, bake.json), the translucency-shader stimuli, opaque and reversed under the diffused and back booths\n"
       "(stimulus_*.png, and all four in stimuli.png), and rating sessions of the shipped protocol\n"
       "answered by simulated observers (sessions.db, remade on every run).",
       {{"out", "DIR", "output folder", "results/demo"},
        {"protocol", "FILE", "protocol for the simulated sessions", "protocols/printed-texture-study.toml"},
        {"set", "FILE", "stimulus set built at the end", "stimuli/default.toml"},
        {"width", "W", "stimulus width in pixels", "640"},
        {"height", "H", "stimulus height in pixels", "480"}},
       0, 0, run_demo},
      {"info", "report a mesh's size, topology and defects",
       "lucent info MESH [--json FILE] [--flip-inward]",
       "Prints what a person preparing a print or a stimulus needs: vertices, triangles, bounding box\n"
       "and a units guess, normals and UVs present, boundary edges and holes, non-manifold edges,\n"
       "connected components, genus where closed, and orientation (signed volume). Reads .gltf, .glb,\n"
       ".ply, .obj and .stl. With --json FILE the same report is written as JSON ('-' for stdout).",
       {{"json", "FILE", "also write the report as JSON to FILE ('-': standard output)", ""},
        {"flip-inward", "", "flip an inward-wound closed mesh before reporting", ""}},
       1, 1, run_info},
      {"repair", "make a scan printable: weld, slivers, duplicate faces, pinch points, holes, orientation",
       "lucent repair MESH --out FIXED.obj|.ply|.glb [--max-hole N] [--weld-tolerance F] [--keep-pinches] [--report FILE.json]",
       "Welds coincident vertices (and those within --weld-tolerance of the diagonal), collapses\n"
       "slivers, drops degenerate and duplicate faces (and face pairs wound both ways), splits pinch\n"
       "points (surfaces that meet at one vertex) and moves the copies apart, fills holes of up to\n"
       "--max-hole boundary edges (ear clipping in the hole's plane; a centroid fan where the outline\n"
       "crosses itself), makes the winding consistent and outward, and says what it changed (text,\n"
       "and FIXED.repair.json). Normals are dropped; a baked mesh keeps its UVs per corner (a filled\n"
       "hole takes its rim's). Walls thinner than --min-wall-mm at --size-mm (the print's size) are\n"
       "pushed apart along their normals. `lucent bake --repair` and `lucent export --repair` repair\n"
       "first (the export also thickens, at its own size).",
       {{"out", "FILE", "the repaired mesh (.obj, .ply or .glb)", ""},
        {"max-hole", "N", "the largest hole filled, in boundary edges", "1000"},
        {"weld-tolerance", "F", "weld vertices closer than F x the diagonal", "0"},
        {"keep-pinches", "", "leave pinch points as they are", ""},
        {"size-mm", "L", "the print's longest side, for the thin walls", "100"},
        {"min-wall-mm", "T", "walls thinner than this at the print size are pushed apart", "0.5"},
        {"no-thicken", "", "leave thin walls as they are", ""},
        {"report", "FILE", "the JSON report", "FIXED.repair.json"}},
       1, 1, run_repair},
      {"bake", "bake an ambient-occlusion texture (Eq. 1) over a UV atlas",
       "lucent bake [MESH] --out DIR [--res " + std::to_string(bake_defaults.resolution) + "] [--samples " +
           std::to_string(bake_defaults.samples) + "] [--denoise S] [--max-distance D] [--seed S]",
       "Keeps the mesh's UVs when they are valid, or makes an atlas; computes for every texel the\n"
       "cosine-weighted open fraction of the hemisphere with Embree (all cores, the same result for\n"
       "any thread count), dilates into the gutters, and writes ao.png (16-bit gray), ao.exr (float),\n"
       "mesh.glb (the mesh with its atlas) and bake.json. Without MESH: the built-in default scene.",
       {{"out", "DIR", "output folder", ""},
        {"res", "N", "texture resolution", std::to_string(bake_defaults.resolution)},
        {"samples", "N", "rays per texel (the most, with --adaptive)", std::to_string(bake_defaults.samples)},
        {"adaptive", "G", "stop a texel once doubling its samples moves it by <= G gray levels of 255 (0: off)",
         num(bake_defaults.adaptive_tolerance * 255.0)},
        {"ao-sampling", "M", "footprint: each texel the mean of Eq. 1 over the surface it covers; point: Eq. 1 at one point of it",
         bake_defaults.footprint ? "footprint" : "point"},
        {"denoise", "S", "blur each texel with its neighbours on the same patch of surface and of a like value, Gaussian sigma S texels (0: off)",
         num(bake_defaults.denoise)},
        {"max-distance", "D", "ray length relative to the bounding-box diagonal (0: unlimited)", num(bake_defaults.max_distance)},
        {"seed", "S", "sample seed", std::to_string(bake_defaults.seed)},
        {"repair", "", "repair the mesh first, as lucent repair does", ""},
        {"max-hole", "N", "with --repair: the largest hole filled, in boundary edges", "1000"},
        {"weld-tolerance", "F", "with --repair: weld vertices closer than F x the diagonal", "0"},
        {"keep-pinches", "", "with --repair: leave pinch points as they are", ""},
        {"ignore-backfaces", "", "rays pass through faces seen from behind", ""},
        {"thickness", "", "also thickness.exr: the distance through the object behind each texel (mesh units)", ""},
        {"dilate", "N", "texels of dilation into the gutters", std::to_string(bake_defaults.dilation)},
        {"threads", "N", "threads (0: all cores)", std::to_string(bake_defaults.threads)}},
       0, 1, run_bake},
      {"textures", "Eq. 2 print textures over a grid; texture 1 and texture 2 (printing paper 3.3)",
       "lucent textures [BAKE_DIR | MESH] [--ao ao.png] [--env FILE.hdr|.exr] --out DIR [options]",
       "Applies Eq. 2 (threshold x gamma grid, default the paper's 4 x 7) to the AO texture, renders\n"
       "the textured object as an opaque Lambertian surface under the environment (visibility-aware\n"
       "irradiance path-traced once with Embree; each candidate is then one texture lookup per pixel;\n"
       "--bounces N renders each in full with interreflections), and picks texture 1 (lowest mean\n"
       "Michelson contrast over the image and nine Gaussian band-pass sub-bands) and texture 2 (largest\n"
       "shading-pattern index against the untextured white object). BAKE_DIR is a lucent bake folder;\n"
       "a MESH without --ao, or nothing (the default scene), is baked first into DIR/bake. Writes\n"
       "textures/, renders/, scores.csv, selection.json, texture1/2.png (+ .exr), combined.png (+ .exr),\n"
       "untextured.png and contact_sheet.png; DIR appears whole or not at all.",
       {{"out", "DIR", "output folder (refused if it exists, unless --overwrite)", ""},
        {"ao", "FILE", "AO texture for MESH (or instead of BAKE_DIR/ao.png)", ""},
        {"env", "FILE", "HDR environment map, equirectangular (.hdr, .exr)", "procedural"},
        {"thresholds", "LIST", "Eq. 2 thresholds, 1..255", "1,64,128,192"},
        {"gammas", "LIST", "Eq. 2 gammas, > 0", "0.5,0.7,1.0,1.5,2.0,2.5,3.0"},
        {"width", "N", "selection render size (square)", "512"},
        {"spp", "N", "irradiance samples per pixel (paths per pixel with --bounces)", "64"},
        {"bounces", "N", "interreflections (0: direct light, factorised)", "0"},
        {"exposure", "E", "display exposure (0: auto from the untextured render)", "0"},
        {"contrast", "michelson|rms", "the contrast that picks texture 1", "michelson"},
        {"views", "N", "score every candidate from N views round the object (turned about +y) and pick by --robust", "1"},
        {"lightings", "LIST", "booths to score under: diffused (the environment), top, front, back", "diffused"},
        {"robust", "mean|worst", "with several views or lightings: pick by the mean over them or by the worst case", "mean"},
        {"view-direction", "X,Y,Z", "the selection camera's direction from the object", "0.35,0.25,1"},
        {"view-transform", "standard|filmic", "the display transform the metrics read: standard (sRGB) or Blender's Filmic "
                                              "(from Blender's OCIO configuration, Debian package blender-data)", "standard"},
        {"ocio-config", "FILE", "Blender's config.ocio for --view-transform filmic (empty: blender-data's)", ""},
        {"shading-medium", "PRESET", "also a candidate family from the translucent object's own shading (path-traced in this "
                                     "medium: marble, skin1, ...) instead of AO", ""},
        {"shading-res", "N", "the shading map's texels a side (resampled to the AO's)", "128"},
        {"shading-spp", "N", "paths per texel of the shading map", "64"},
        {"size-mm", "L", "print size of the object's longest side, for the shading map's medium", "100"},
        {"combine", "W", "also score the combined texture, gray level W x texture 1 + (1 - W) x texture 2 (negative: none)", "0.5"},
        {"ao-encoding", "E", "Eq. 2's gray levels: srgb (255 x sRGB-encoded AO, as a Blender 8-bit PNG bake holds), linear "
                             "(255 x AO), stored (the AO file's values as they are)", "srgb"},
        {"bands", "LIST", "sub-band centres, cycles per image width", "20,40,60,80,100,120,140,160,180"},
        {"band-width", "F", "sub-band full width at half maximum, cycles per image width", "20"},
        {"mask-blur", "PX", "object-mask blur sigma in pixels (0: none)", "4"},
        {"bake-res", "N", "AO resolution when baking first", kQuickBakeRes},
        {"bake-samples", "N", "AO samples when baking first", kQuickBakeSamples},
        {"seed", "S", "sample seed", "1"},
        {"threads", "N", "threads (0: all cores)", "0"},
        {"overwrite", "", "replace DIR if it exists", ""}},
       0, 1, run_textures},
      {"export", "textured mesh packages for full-colour 3D printers (OBJ, WRL, 3MF, GLB)",
       "lucent export MESH_OR_BAKE_DIR --texture PNG[,PNG...] --out DIR [--format obj|wrl|3mf|glb|all] [--size-mm L]",
       "Scales the longest side to --size-mm millimetres, turns the model Z up and rests it on z = 0,\n"
       "runs the pre-flight (holes, non-manifold edges, orientation, degenerate faces, walls thinner\n"
       "than --min-wall-mm by ray casting) and writes DIR/GEOMETRY_TEXTURE/ with the files, the\n"
       "texture as 8-bit sRGB PNG, preflight.json, preflight.txt and a README. A mesh that is not\n"
       "printable is refused with the counts and places unless --force. The folder appears whole or\n"
       "not at all and an existing one is kept unless --overwrite.",
       {{"out", "DIR", "parent folder of the sample folders", ""},
        {"texture", "PNG", "print texture(s), comma-separated: one sample each", ""},
        {"format", "LIST", "obj, wrl, 3mf, glb or all (comma-separated)", "all"},
        {"size-mm", "L", "longest side in millimetres", "100"},
        {"min-wall-mm", "T", "thinnest wall the printer builds", "0.5"},
        {"up", "y|z", "the input's up axis", "y"},
        {"name", "NAME", "sample folder name (one texture)", "GEOMETRY_TEXTURE"},
        {"title", "TEXT", "3MF Title metadata (default: the sample folder's name)", ""},
        {"designer", "TEXT", "3MF Designer metadata", "Lucent"},
        {"calibration", "FILE", "the printer's correction (lucent calibrate-print --measured): applied to the texture, recorded in preflight.json", ""},
        {"repair", "", "repair the mesh first, as lucent repair does", ""},
        {"max-hole", "N", "with --repair: the largest hole filled, in boundary edges", "1000"},
        {"weld-tolerance", "F", "with --repair: weld vertices closer than F x the diagonal", "0"},
        {"keep-pinches", "", "with --repair: leave pinch points as they are", ""},
        {"force", "", "write even when the pre-flight fails", ""},
        {"overwrite", "", "replace an existing sample folder", ""}},
       1, 1, run_export},
      {"calibrate-print", "a gray-ramp tile to print, and the printer's correction from its measurements",
       "lucent calibrate-print --out DIR [--levels LIST] [--patch-mm L] | --measured FILE.csv --out CALIBRATION.json",
       "Without --measured: writes DIR/tile/ (a 2 mm slab of patches at the gray levels the print textures\n"
       "use, as a print package: OBJ, WRL, 3MF, GLB) and DIR/patches.csv (each patch's level and place in mm).\n"
       "Print it, measure each patch (CIE L* or reflectance, e.g. with a spectrophotometer) and write a CSV\n"
       "with the header level,L* or level,reflectance. With --measured FILE.csv: the 1-D correction that makes\n"
       "a texture gray level g print at reflectance srgb_decode(g / 255) of the printer's white, written as\n"
       "CALIBRATION.json for lucent export --calibration.",
       {{"out", "PATH", "folder for the tile, or the calibration file with --measured", ""},
        {"levels", "LIST", "gray levels of the patches", "1,16,32,48,64,80,96,112,128,144,160,176,192,208,224,240,255"},
        {"patch-mm", "L", "side of a patch in millimetres", "10"},
        {"measured", "FILE", "the printed patches' measurements: level,L* or level,reflectance", ""},
        {"overwrite", "", "replace an existing tile folder", ""}},
       0, 0, run_calibrate_print},
      {"stimuli", "build a stimulus set: bake, textures, export, renders, rebuilt only where inputs changed",
       "lucent stimuli build|status SET.toml [--mesh-root DIR] [--env-root DIR] [--out DIR]",
       "build: per geometry of the set, bake -> textures -> export packages -> screen renders (lighting\n"
       "presets x areas x textures), each stage skipped when the hash of its inputs and parameters\n"
       "matches its last build; writes stimuli/build/<set>/ (or --out) with manifest.json, overview.png\n"
       "and index.html. A geometry that fails does not stop the others (exit 1 or 2 names it).\n"
       "status: which stages are stale and why, without building. See stimuli/README.md.",
       {{"mesh-root", "DIR", "folder that relative mesh paths start from", "the set file's folder"},
        {"env-root", "DIR", "folder that a relative environment path starts from", "the set file's folder"},
        {"out", "DIR", "build folder", "stimuli/build/<set>"}},
       2, 2, run_stimuli},
      {"render", "render stimuli with the translucency shader, offscreen",
       "lucent render [MESH | STIMULUS.toml ...] --out IMAGE|DIR [options]",
       "Renders with Ward's model and the reversed diffuse term (contrast-reversing rendering,\n"
       "Eq. 5-7) in an offscreen OpenGL context (EGL; no display needed). Give meshes or\n"
       "STIMULUS.toml files (see stimuli/README.md; several go to --out DIR as NAME.png), or nothing\n"
       "for the built-in default scene. IMAGE.png is 8-bit sRGB after the display transform;\n"
       "IMAGE.exr is linear radiance. Options override the stimulus files' values.",
       with_stimulus_options({{"out", "IMAGE|DIR", "output image, or folder for several stimuli", ""},
                              {"format", "png|exr", "file type when writing to a folder", "png"},
                              {"lambert", "", "plain Lambert preview of the geometry instead", ""},
                              {"effects", "all|auto", "auto: leave out each optional effect (specular, texture, ambient, "
                               "shadows, occlusion) whose omission changes a 160 x 120 probe by less than --tolerance; reports "
                               "what it kept and the time saved", "all"},
                              {"tolerance", "E", "relative RMSE an omitted effect may cost (--effects auto)", "0.01"}}),
       0, 1000, run_render},
      {"reference", "path-traced reference of a stimulus (volumetric, physically based)",
       "lucent reference [STIMULUS.toml | MESH] --out IMAGE.exr|png [--spp N] [--medium PRESET] [options]",
       "Renders the stimulus with the volumetric path tracer: the object filled with the medium of\n"
       "the stimulus file's [medium] section (or --medium PRESET; marble when neither is given)\n"
       "behind a dielectric boundary, under the same booth and camera as `lucent render`. Coefficients\n"
       "are per mm at medium.size_mm. IMAGE.exr is linear radiance, IMAGE.png goes through the same\n"
       "display transform as `lucent render`; IMAGE.json beside it records spp, seconds and the noise\n"
       "(RMS standard error of the pixels' luminance). Ctrl-C stops without writing anything.\n"
       "--effects report measures, on a quarter-size pilot, what each effect the scene has changes in\n"
       "the image when left out (scattering beyond 1, 2, 4 events, the boundary, the anisotropic phase,\n"
       "shadows, interreflection, the environment's detail) and its time; --effects auto then leaves\n"
       "out those that contribute at most --tolerance (relative RMSE, the pilot's noise taken out).",
       with_stimulus_options({{"out", "IMAGE", "output image (.exr or .png)", ""},
                              {"spp", "N", "samples per pixel", "64"},
                              {"medium", "PRESET", "marble, skimmilk, wholemilk, skin1, skin2, cream, ketchup, apple, jade", ""},
                              {"seed", "S", "random seed", "1"},
                              {"threads", "N", "threads (0: all cores)", "0"},
                              {"effects", "WHAT", "all; report (measure each effect's contribution); auto (leave out those under --tolerance); or orders=N,no-boundary,no-anisotropy,no-shadows,no-interreflection,no-environment-detail", "all"},
                              {"tolerance", "E", "relative RMSE an effect may contribute (noise taken out) to be left out (auto)", "0.01"},
                              {"pilot-spp", "N", "spp of the effect measurements (at a quarter of the size)", "64"},
                              {"export-scene", "FILE.json", "also write the scene as traced (FILE.json, FILE.obj) for another "
                               "renderer: scripts/cycles_reference.py renders it in Blender's Cycles", ""}}),
       0, 1, run_reference},
      {"compare", "one image against a reference: best scale, relative RMSE, the translucency cues",
       "lucent compare REFERENCE.exr IMAGE.exr [--sheet OUT.png] [--json FILE]",
       "Measures IMAGE against REFERENCE (both linear RGBA of one size, alpha the object's coverage) as\n"
       "bench translucency does: the exposure scale that fits IMAGE best over the reference's object,\n"
       "the relative linear RMSE after it, the sub-band Michelson contrast and shading-pattern index of\n"
       "both, the silhouette-edge profile, and how well the silhouettes agree (IoU). Two renders of one\n"
       "scene with different seeds give sqrt(2) x each one's relative noise. --sheet writes the\n"
       "reference, IMAGE at its scale and the error map side by side.",
       {{"sheet", "OUT.png", "reference | image | error map", ""}, {"json", "FILE", "the numbers as JSON", ""}},
       2, 2, run_compare},
      {"fit", "fit the shader's parameters to the path-traced reference",
       "lucent fit [STIMULUS.toml | MESH] [--spp N | --reference IMG.exr] [--fit-mode all|both|reversed|opaque|translucent] [--write FITTED.toml]",
       "Renders the stimulus's path-traced reference (or reads one written by lucent reference), then\n"
       "fits the shader's parameters to it with NLopt's BOBYQA, minimising the relative RMSE after the\n"
       "best exposure scale: rho_d, rho_s, alpha, a, L_i and k_a of Ward with reversed diffuse (Eq. 3/7)\n"
       "and opaque (Eq. 6), and rho_d, a, L_i, k_a, the boundary's roughness and the back form's share of\n"
       "the translucent mode (both: the paper's two modes; all: the three). The shader's image has the\n"
       "stimulus's samples per pixel (image.samples, --pixel-samples). Prints the error before and after\n"
       "per mode; --write saves the best fit as a stimulus file (the scale folded into image.exposure);\n"
       "--json the numbers.",
       with_stimulus_options({{"spp", "N", "samples per pixel of the reference", "128"},
                              {"reference", "IMG.exr", "a reference from lucent reference (RGBA EXR)", ""},
                              {"medium", "PRESET", "the medium when the stimulus has no [medium]", "marble"},
                              {"fit-mode", "MODE", "all, both (reversed and opaque), reversed, opaque or translucent", "all"},
                              {"max-evaluations", "N", "optimiser budget per mode", "400"},
                              {"write", "FILE.toml", "the fitted stimulus", ""},
                              {"json", "FILE", "the fits as JSON", ""}}),
       0, 1, run_fit},
      {"bench", "measure speed and accuracy (render, ao, textures, translucency, vertex, app)",
       "lucent bench render|ao|textures|translucency|vertex|app [MESH | STIMULUS.toml ...] [--frames N] [--json FILE] [options]",
       "render: milliseconds per frame of the translucency shader in opaque and reversed mode at\n"
       "1920 x 1080 offscreen (frames alternate between the two, so their ratio is fair on a busy\n"
       "machine), the C++ twin's time for the same pixels, and frames per second. One row per mesh\n"
       "(the default scene when none is given), e.g. lucent bench render ../shared/data/meshes/*/*.obj\n"
       "vertex: the translucent mode's per-vertex thickness (4..1024 directions) and AO (16..1024)\n"
       "against a sphere's analytic thickness 4R/3 and converged (4096-direction) references on the\n"
       "default scene and each MESH: RMS and largest error and seconds per count, in one run.\n"
       "ao: per sample count 16..--max-samples, the RMSE of the AO bake against a converged reference\n"
       "on a fixed subset of texels, seconds and rays/s of the whole bake, and the ratio to Embree's raw\n"
       "occlusion throughput on the same mesh in the same run; and where RMSE reaches 1/255.\n"
       "textures: per irradiance spp (4..256) the largest error of both selection scores against a\n"
       "--reference-spp render and whether texture 1 and 2 change, the seconds of the irradiance pass\n"
       "and per candidate; the choices at a stimulus set's bake and selection with the AO encoding, the\n"
       "bake's denoiser and the view transform changed (does texture 1 or 2 change?); then the\n"
       "factorised render against full path tracing with 1-3 bounces at --bounce-width (row 0: the\n"
       "factorised render reseeded, the noise floor). --environment FILE.hdr.\n"
       "translucency: per mesh x --lighting LIST (default " + std::string(BenchDefaults::translucency_lightings) +
           ") x --media, a --reference-spp path-traced reference, then\n"
       "each shader variant (opaque Eq. 6, reversed Eq. 3/7, translucent, and translucent without its\n"
       "attenuation or phase lobe; with and without specular; the depth map's size; 1..64 samples per\n"
       "pixel; ms per image, every sample's pass and the read-back) and\n"
       "the path tracer at 1, 4, 16 .. --max-spp spp (seconds): relative RMSE after the best exposure\n"
       "scale, mean sub-band Michelson contrast, shading-pattern index against the reference, the\n"
       "silhouette-edge profile's RMS difference; then the path tracer at the largest row's spp and seed\n"
       "without each effect the scene has (scattering orders, boundary, anisotropy, shadows,\n"
       "interreflection, environment detail; --no-effects skips them), each with its contribution (the\n"
       "unscaled error it adds over the full row's, the shared noise taken out); --out DIR gets\n"
       "table.json and sheet.png.\n"
       "app: opens `lucent app` (needs a display: xvfb-run), bakes MESH (or the default scene) with\n"
       "--bake-res/--bake-samples on its job thread from frame 10, quits when the bake ends, and prints\n"
       "the frame times during the bake and otherwise (median, p95, p99, worst) against the 33 ms budget.",
       with_stimulus_options({{"frames", "N", "timed frames per variant (render; " + std::to_string(BenchDefaults::render_frames) +
                                   "), per stimulus (translucency; " + std::to_string(BenchDefaults::translucency_frames) + ")", ""},
                              {"json", "FILE", "also write the table as JSON", ""},
                              {"res", "N", "texture resolution (ao)", "1024"},
                              {"reference-samples", "N", "samples of the reference (ao)", "8192"},
                              {"max-samples", "N", "largest sample count (ao)", "4096"},
                              {"adaptive", "G", "adaptive tolerance in gray levels (ao)", "0.5"},
                              {"denoise", "S", "sigma in texels of the denoised column (ao)", "0.7"},
                              {"reference-spp", "N", "irradiance spp of the reference (textures; " +
                                   std::to_string(BenchDefaults::textures_reference_spp) + "), spp of the reference (translucency; " +
                                   std::to_string(BenchDefaults::translucency_reference_spp) + ")", ""},
                              {"bounce-width", "N", "render size of the bounce comparison (textures)", "192"},
                              {"bake-res", "N", "AO resolution of the bake (app)", kQuickBakeRes},
                              {"bake-samples", "N", "AO samples of the bake (app)", kQuickBakeSamples},
                              {"out", "DIR", std::string("working folder (app; ") + BenchDefaults::app_out + "), output folder (translucency; " +
                                   BenchDefaults::translucency_out + ")", ""},
                              {"media", "LIST", "medium presets, or stimulus for each file's own [medium] (translucency)", "marble,skin1"},
                              {"max-spp", "N", "largest path-tracer spp row (translucency)", "64"},
                              {"no-effects", "", "no rows without each effect (translucency)", ""}}),
       1, 1000, run_bench},
      {"session", "run a session of any protocol: rating, slider, paired comparison or matching (window, or headless)",
       "lucent session PROTOCOL --participant ID --db DB [--info k=v,...] [--latin-row N|participant]\n"
       "               [--headless --responses FILE.csv | --simulate SEED] [--data-dir DIR]",
       "Runs the protocol's trials for one participant and stores every response in DB (SQLite)\n"
       "before the next trial is shown. Running the same participant again resumes at the first\n"
       "unanswered trial with the same schedule; a finished session runs again only with --rerun.\n"
       "The protocol's response method sets the keys: 0-9 rate on a scale; Left/Right move a slider\n"
       "and Enter confirms it; Left/Right (or 1/2 in sequence) choose in a paired comparison;\n"
       "Q/A, W/S, E/D adjust the shader in a match and Enter accepts it. Enter goes on, Space\n"
       "pauses, Esc stops (answers are kept). The first screen asks the protocol's participant_info\n"
       "fields (Tab moves between them); headless, they come from --info.\n"
       "--present physical (default) tells the experimenter which printed sample to place;\n"
       "--present screen shows each trial's stimulus (stimuli.screen or stimuli.set), at the\n"
       "protocol's [display] visual angle, with the panels beside it, not over it.\n"
       "--headless takes the answers from a CSV in the import format, matched by condition;\n"
       "--simulate SEED answers as a simulated observer (stored as such).\n"
       "Beside DB, DIR gets a wide CSV per session written as it runs\n"
       "(study-NAME_subject-ID_session-N_data.csv) and a timestamped event log (_events.tsv).",
       {{"participant", "ID", "participant identifier", ""},
        {"db", "DB", "SQLite database (created if absent)", ""},
        {"info", "K=V,...", "the participant form's fields (headless)", ""},
        {"latin-row", "N|participant", "Latin-square row (participant: the ID's number - 1)", "next live row"},
        {"data-dir", "DIR", "the per-session CSV and event log", "DB's folder/NAME-sessions"},
        {"headless", "", "no window: answers from --responses", ""},
        {"responses", "FILE.csv", "answers for --headless (import format)", ""},
        {"simulate", "SEED", "a simulated observer answers (headless)", ""},
        {"seed", "S", "schedule seed for a new session", "from protocol and participant"},
        {"rerun", "", "run a finished participant again, as a new session", ""},
        {"present", "MODE", "physical or screen", "physical"},
        {"fullscreen", "", "participant view full screen on the last monitor", ""},
        {"status", "FILE", "write the experimenter's status (JSON) to FILE; SIGUSR1 pauses, SIGTERM stops", ""},
        {"participant-only", "", "no experimenter strip in the window (the experimenter watches --status)", ""},
        {"screenshot-dir", "DIR", "save each trial's first frame as DIR/trial-NNN.png (a record of what was shown)", ""}},
       1, 1, run_session},
      {"import", "import responses gathered elsewhere (CSV)",
       "lucent import PROTOCOL --db DB --csv FILE",
       "Imports ratings (or slider values) from paper forms or another runner, in the long format\n"
       "participant,<every factor>,rating|value[,trial][,timestamp][,rt_ms] (the 2023 protocol:\n"
       "participant,geometry,texture,lighting,area,view,rating).\n"
       "Every row is checked against the protocol (levels, the scale, duplicate cells); a file with\n"
       "any bad row is refused whole, with the line numbers. Data already in DB is never overwritten.",
       {{"db", "DB", "SQLite database", ""}, {"csv", "FILE", "the responses", ""}},
       1, 1, run_import},
      {"tables", "tables by any factor, Tables 1-4, paired and matching analyses, from a session database",
       "lucent tables --db DB [--protocol P] [--by F[,G]] [--preset auto|paper2023|none]\n"
       "              [--format csv,md,latex,html,plots,psychds|all] [--out DIR] [--complete-only]",
       "Means by any factor or pair of factors (--by, repeatable as F;G,H), for any protocol; for the\n"
       "2023 paper's design its Tables 1-4 (preset paper2023: each participant's repeated ratings of\n"
       "a cell averaged first; a cell is the mean over participants), with n, SD and 95 % intervals\n"
       "per cell, Wilcoxon signed-rank tests of each texture against no texture (Holm), box plots\n"
       "(PNG, SVG). A paired comparison gets proportions with exact binomial intervals, position bias,\n"
       "Thurstone Case V and Bradley-Terry scale values; a matching the mean matched parameters per\n"
       "condition. Also: the Latin-square balance of the live participants, participants.tsv, one\n"
       "self-contained HTML report and a Psych-DS dataset. Incomplete data is listed.",
       {{"db", "DB", "session database", ""},
        {"protocol", "P", "protocol file (default: the one stored in DB)", ""},
        {"by", "F[,G][;...]", "means by these factors (one or two per table)", "each factor, or the preset"},
        {"preset", "NAME", "auto, paper2023 or none", "auto"},
        {"format", "LIST", "comma-separated formats", "all"},
        {"out", "DIR", "output folder", "results/tables"},
        {"complete-only", "", "only finished sessions", ""}},
       0, 0, run_tables},
      {"view", "the real-time stimulus viewer (a window)",
       "lucent view [MESH | STIMULUS.toml] [options]",
       "Opens a window with the stimulus under the translucency shader: orbit camera, every parameter\n"
       "as a slider and as keys (listed in the window), mode and lighting switches, screenshots\n"
       "(P, to --screenshot-dir) and the frame time. Needs a display (X11, or xvfb-run).",
       with_stimulus_options({{"screenshot-dir", "DIR", "where P saves screenshots", "results/screenshots"},
                              {"frames", "N", "quit after N frames (0: run until closed)", "0"}}),
       0, 1, run_view},
  };
  return list;
}

const Command& command(const std::string& name) {
  for (const Command& c : commands())
    if (c.name == name) return c;
  ::lucent::detail::check_failed(__FILE__, __LINE__, "no command '" + name + "'");
}

int main(int argc, char** argv) {
  std::vector<std::string> argv_s(argv + 1, argv + argc);
  if (argv_s.empty()) {
    // The application where there is a display; the overview of the commands otherwise.
    const char* display = std::getenv("DISPLAY");
    if (display && *display) {
      Args app;
      app.options_ = &command("app").options;
      return run_app(app);
    }
    print_overview(std::cerr);
    std::cerr << "(with a display, `lucent` alone opens the application: lucent app --help)\n";
    return kBadUsage;
  }
  const std::string& first = argv_s[0];
  if (first == "--help" || first == "-h" || first == "help") {
    print_overview(std::cout);
    return kOk;
  }
  if (first == "--version") {
    std::cout << "lucent " << kVersion << "\n";
    return kOk;
  }
  const Command* cmd = nullptr;
  for (const Command& c : commands())
    if (c.name == first) cmd = &c;
  if (!cmd) {
    std::cerr << "lucent: unknown command '" << first << "'; valid commands: " << valid_names() << "\n"
              << "Run 'lucent --help' for what each does.\n";
    return kBadUsage;
  }

  Args args;
  args.options_ = &cmd->options;
  for (size_t i = 1; i < argv_s.size(); ++i) {
    const std::string& a = argv_s[i];
    if (a == "--help" || a == "-h") {
      print_help(*cmd);
      return kOk;
    }
    if (a.rfind("--", 0) == 0 && a.size() > 2) {
      std::string name = a.substr(2), val;
      bool has_inline = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        val = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_inline = true;
      }
      const Option* opt = nullptr;
      for (const Option& o : cmd->options)
        if (o.name == name) opt = &o;
      if (!opt) {
        std::cerr << "lucent " << cmd->name << ": unknown option --" << name << "\nusage: " << cmd->usage << "\n";
        return kBadUsage;
      }
      if (opt->value_name.empty()) {
        if (has_inline) {
          std::cerr << "lucent " << cmd->name << ": --" << name << " takes no value\n";
          return kBadUsage;
        }
        args.flags_[name] = true;
      } else {
        if (!has_inline) {
          if (i + 1 >= argv_s.size()) {
            std::cerr << "lucent " << cmd->name << ": --" << name << " needs a value (" << opt->value_name << ")\n";
            return kBadUsage;
          }
          val = argv_s[++i];
        }
        args.values_[name] = val;
      }
    } else {
      args.positional.push_back(a);
    }
  }
  if (args.positional.size() < cmd->min_positional || args.positional.size() > cmd->max_positional) {
    std::cerr << "lucent " << cmd->name << ": expected "
              << (cmd->min_positional == cmd->max_positional ? std::to_string(cmd->min_positional)
                                                             : std::to_string(cmd->min_positional) + " to " +
                                                                   std::to_string(cmd->max_positional))
              << " argument(s), got " << args.positional.size() << "\nusage: " << cmd->usage << "\n";
    return kBadUsage;
  }
  return cmd->run(args);
}

}  // namespace lucent::cli
