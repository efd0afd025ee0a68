// The `lucent` command line as a user meets it: exit codes, help, errors, outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "io/image_io.h"
#include "io/mesh_import.h"
#include "render/stimulus_file.h"
#include "core/colour.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;

using CliRun = test::ProcessRun;

CliRun lucent(const std::string& args) { return test::run_lucent(args); }
bool has(const CliRun& r, const std::string& s) { return test::output_has(r, s); }

TEST(Cli, VersionAndOverview) {
  CliRun v = lucent("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_TRUE(has(v, "lucent 0.")) << v.output;
  CliRun h = lucent("--help");
  EXPECT_EQ(h.code, 0);
  for (const char* c : {"demo", "info", "render"}) EXPECT_TRUE(has(h, c)) << c;
  // No command and no display: the overview on stderr (with a display, the application opens).
  EXPECT_EQ(test::run_command(std::string("env -u DISPLAY '") + LUCENT_BINARY + "'").code, 2);
}

TEST(Cli, UnknownCommandListsTheValidOnes) {
  CliRun r = lucent("bake-it");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "unknown command 'bake-it'"));
  EXPECT_TRUE(has(r, "valid commands: app, demo, info, repair, bake, textures, export, calibrate-print, stimuli, render, reference, compare, fit, bench, session, import, tables, view")) << r.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* c : {"app", "demo", "info", "bake", "textures", "export", "calibrate-print", "stimuli", "render", "reference", "compare", "fit", "bench", "session", "import", "tables", "view"}) {
    CliRun r = lucent(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_TRUE(has(r, std::string("usage: lucent ") + c)) << r.output;
  }
}

TEST(Cli, BadUsageExitsTwo) {
  EXPECT_EQ(lucent("info").code, 2);                        // missing MESH
  EXPECT_EQ(lucent("info a.obj b.obj").code, 2);            // too many
  CliRun opt = lucent("render --colour red");
  EXPECT_EQ(opt.code, 2);
  EXPECT_TRUE(has(opt, "unknown option --colour"));
  EXPECT_EQ(lucent("render").code, 2);                      // --out missing
  CliRun w = lucent("render --out x.png --width 0");
  EXPECT_EQ(w.code, 2);
  EXPECT_TRUE(has(w, "--width: 0 is out of range")) << w.output;
  EXPECT_TRUE(has(lucent("render --out x.png --height tall"), "not a whole number"));
  // The app's frame-time benchmark needs a window: without a display it says so.
  CliRun app = test::run_command(std::string("env -u DISPLAY '") + LUCENT_BINARY + "' bench app");
  EXPECT_EQ(app.code, 2);
  EXPECT_TRUE(has(app, "needs a display (run it under xvfb-run")) << app.output;
}

TEST(Cli, InfoOnABrokenMeshNamesTheFileAndElement) {
  TempDir dir;
  test::write_file(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  CliRun r = lucent("info '" + (dir / "bad.obj").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "bad.obj: line 4: face corner 3 refers to vertex 9")) << r.output;
}

TEST(Cli, InfoWritesJson) {
  TempDir dir;
  test::write_file(dir / "cube.obj",
                   "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                   "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n");
  CliRun r = lucent("info '" + (dir / "cube.obj").string() + "' --json '" + (dir / "cube.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "watertight      yes"));
  const auto j = nlohmann::json::parse(test::read_file(dir / "cube.json"));
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_EQ(j["triangles"], 12);
  EXPECT_EQ(j["genus"], 0);
  EXPECT_EQ(j["orientation"], "outward");
  EXPECT_EQ(j["holes"], 0);
  EXPECT_NEAR(j["signed_volume"].get<double>(), 1.0, 1e-9);
}

TEST(Cli, RenderWritesAnImageOfTheAskedSize) {
  TempDir dir;
  CliRun r = lucent("render --out '" + (dir / "s.png").string() + "' --width 120 --height 90");
  ASSERT_EQ(r.code, 0) << r.output;
  Result<Image> img = read_image(dir / "s.png");
  ASSERT_TRUE(img.ok()) << img.error().message;
  EXPECT_EQ(img->width, 120);
  EXPECT_EQ(img->height, 90);
  // No partial file is left beside it.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
}

TEST(Cli, RendersAStimulusSetInOneCall) {
  TempDir dir;
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/";
  CliRun r = lucent("render '" + ex + "default-reversed-back.toml' '" + ex + "default-opaque-diffused.toml' --out '" +
                    dir.path().string() + "' --width 64 --height 48");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"default-reversed-back.png", "default-opaque-diffused.png"}) {
    Result<Image> img = read_image(dir / f);
    ASSERT_TRUE(img.ok()) << f;
    EXPECT_EQ(img->width, 64);
    EXPECT_EQ(img->channels, 3);
  }
  EXPECT_TRUE(has(r, "reversed+specular+directional+ambient, back")) << r.output;
}

TEST(Cli, RenderWritesLinearExr) {
  // The same render to EXR and PNG: the PNG is the display transform of the EXR (clamp, then
  // sRGB-encode, 8 bits), pixel by pixel; an sRGB-encoded or clamped EXR fails one of the two.
  TempDir dir;
  const std::string opts = " --width 40 --height 30 --lighting back";
  CliRun r = lucent("render --out '" + (dir / "s.exr").string() + "'" + opts);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(lucent("render --out '" + (dir / "s.png").string() + "'" + opts).code, 0);
  Result<Image> img = read_image(dir / "s.exr"), png = read_image(dir / "s.png");
  ASSERT_TRUE(img.ok() && png.ok());
  ASSERT_EQ(img->channels, 4);
  ASSERT_EQ(png->width, 40);
  float peak = 0.0f;
  int midtones = 0, bad = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = img->at(x, y, c);
        ASSERT_TRUE(std::isfinite(v));
        peak = std::max(peak, v);
        const float want = srgb_encode(std::clamp(v, 0.0f, 1.0f));
        if (std::abs(png->at(x, y, std::min(c, png->channels - 1)) - want) > 0.6f / 255 && ++bad <= 5)
          ADD_FAILURE() << x << "," << y << " channel " << c << ": EXR " << v << ", PNG " << png->at(x, y, c);
        midtones += v > 0.05f && v < 0.5f;  // where linear and sRGB differ by 0.1 to 0.25
      }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(midtones, 100);
  // Reversed and back-lit: where I_front is 0 the diffuse term is L_i = 1 and the ambient and
  // specular terms add to it, so a linear EXR exceeds 1 where a display image cannot.
  EXPECT_GT(peak, 1.0f);
}

TEST(Cli, RenderRefusesBadStimulusOptions) {
  CliRun r = lucent("render --out x.png --lighting sunset");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "unknown lighting 'sunset'")) << r.output;
  EXPECT_TRUE(has(lucent("render --out x.png --alpha 0"), "--alpha: 0 is out of range"));
  EXPECT_EQ(lucent("render --out x.png --mode glass").code, 2);
  CliRun p = lucent("render --out x.png --pixel-samples 5");
  EXPECT_EQ(p.code, 2);
  EXPECT_TRUE(has(p, "--pixel-samples: pixel samples 5 is not a square number")) << p.output;
}

TEST(Cli, BakeWritesTheTextureTheMeshAndTheReport) {
  TempDir dir;
  CliRun r = lucent("bake --out '" + dir.path().string() + "' --res 128 --samples 32");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "baked default scene:")) << r.output;
  Result<Image> ao = read_image(dir / "ao.png");
  ASSERT_TRUE(ao.ok());
  EXPECT_EQ(ao->width, 128);
  EXPECT_EQ(ao->channels, 1);
  float lo = 1, hi = 0;
  for (float v : ao->pixels) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi - lo, 0.2f);  // the crevices are darker than the fins
  Result<Image> exr = read_image(dir / "ao.exr");
  ASSERT_TRUE(exr.ok());
  Result<ImportedMesh> glb = import_mesh(dir / "mesh.glb");
  ASSERT_TRUE(glb.ok()) << glb.error().message;
  EXPECT_TRUE(glb->mesh.has_uvs());
  EXPECT_EQ(glb->mesh.triangle_count(), 81920u);
  const auto j = nlohmann::json::parse(test::read_file(dir / "bake.json"));
  EXPECT_EQ(j["options"]["samples"], 32);
  EXPECT_EQ(j["rays"].get<size_t>(), j["texels"].get<size_t>() * 32);
  // The utilisation is the share of texel centres inside a UV triangle: counted here from the
  // mesh.glb's UVs.
  {
    const double counted = double(test::uv_texels(glb->mesh, 128, 1).size()) / (128.0 * 128.0);
    EXPECT_NEAR(j["atlas"]["utilization"].get<double>(), counted, 8.0 / (128 * 128));  // centres on an edge: float UVs
    EXPECT_GT(counted, 0.05);
  }
  EXPECT_EQ(lucent("bake --out '" + dir.path().string() + "' --res 4").code, 2);
  // The denoiser is on by default and recorded; --denoise 0 turns it off: the same bake without it
  // differs, and is rougher (the mean step between covered neighbours is larger); a negative
  // sigma is refused.
  EXPECT_NEAR(j["options"]["denoise"].get<double>(), 0.7, 1e-6);
  r = lucent("bake --out '" + (dir / "raw").string() + "' --res 128 --samples 32 --denoise 0");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto jd = nlohmann::json::parse(test::read_file(dir / "raw" / "bake.json"));
  EXPECT_EQ(jd["options"]["denoise"].get<double>(), 0.0);
  Result<Image> raw = read_image(dir / "raw" / "ao.exr");
  ASSERT_TRUE(raw.ok());
  ASSERT_EQ(raw->pixels.size(), exr->pixels.size());
  EXPECT_NE(raw->pixels, exr->pixels);
  auto roughness = [](const Image& a) {  // the mean |step| between horizontal neighbours inside the charts
    double sum = 0;
    int n = 0;
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x + 1 < a.width; ++x)
        if (a.at(x, y, 0) > 0 && a.at(x + 1, y, 0) > 0) {
          sum += std::abs(a.at(x, y, 0) - a.at(x + 1, y, 0));
          ++n;
        }
    return sum / std::max(n, 1);
  };
  EXPECT_LT(roughness(*exr), roughness(*raw));
  r = lucent("bake --out '" + dir.path().string() + "' --denoise -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "denoise")) << r.output;
}

TEST(Cli, BakeThicknessWritesTheDistanceThroughTheObjectInTheAtlas) {
  // --thickness adds thickness.exr in the same atlas. On a sphere of radius 1 every texel's is the
  // cosine-weighted mean chord, 4/3 (raytrace/thickness.h), within the 64 samples' noise.
  TempDir dir;
  const Mesh sphere = test::icosphere(1.0f, 3);
  std::string obj;
  for (const glm::vec3& p : sphere.positions) obj += "v " + std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
  for (size_t i = 0; i < sphere.indices.size(); i += 3)
    obj += "f " + std::to_string(sphere.indices[i] + 1) + " " + std::to_string(sphere.indices[i + 1] + 1) + " " +
           std::to_string(sphere.indices[i + 2] + 1) + "\n";
  test::write_file(dir / "sphere.obj", obj);
  CliRun r = lucent("bake '" + (dir / "sphere.obj").string() + "' --out '" + (dir / "bake").string() +
                    "' --res 128 --samples 16 --thickness");
  ASSERT_EQ(r.code, 0) << r.output;
  Result<Image> t = read_image(dir / "bake" / "thickness.exr");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->width, 128);
  size_t covered = 0;
  double sum = 0;
  for (float x : t->pixels) {
    ASSERT_TRUE(std::isfinite(x));
    if (x <= 0.0f) continue;  // outside the charts and their dilation
    ++covered;
    sum += x;
    EXPECT_NEAR(x, 4.0 / 3.0, 0.2);
  }
  ASSERT_GT(covered, 2000u);
  EXPECT_NEAR(sum / double(covered), 4.0 / 3.0, 0.02);
  const auto j = nlohmann::json::parse(test::read_file(dir / "bake" / "bake.json"));
  EXPECT_EQ(j["thickness"]["file"], "thickness.exr");
  EXPECT_EQ(j["thickness"]["units"], "mesh");
}

TEST(Cli, RenderEffectsAutoLeavesOutWhatCostsLessThanTheTolerance) {
  // A matte stimulus (rho_s 0) has no specular to leave out; under the top lamp its shadows and
  // ambient are measured: a huge tolerance leaves both out, a zero one keeps both.
  TempDir dir;
  CliRun r = lucent("render --lighting top --mode opaque --rho-s 0 --effects auto --tolerance 10 --width 96 --height 72 --out '" +
                    (dir / "a.png").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "left out ambient")) << r.output;
  EXPECT_TRUE(has(r, "left out shadows")) << r.output;
  EXPECT_FALSE(has(r, "specular")) << r.output;
  EXPECT_TRUE(has(r, "opaque+directional, top)")) << r.output;  // the variant it rendered with
  r = lucent("render --lighting top --mode opaque --rho-s 0 --effects auto --tolerance 0 --width 96 --height 72 --out '" +
             (dir / "b.png").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "kept ambient")) << r.output;
  EXPECT_TRUE(has(r, "kept shadows")) << r.output;
  EXPECT_EQ(lucent("render --effects some --out '" + (dir / "c.png").string() + "'").code, 2);
}

TEST(Cli, BenchAoWritesItsAccuracyAgainstTimeTable) {
  // The table's machinery on the default scene, small: every row with its error, time and
  // throughput, the error falling with the samples, the denoised error below the plain one at
  // these counts, the sorted-against-in-order comparison. (Its speeds are measured, not asserted.)
  TempDir dir;
  const std::string json = (dir / "ao.json").string();
  CliRun r = lucent("bench ao --res 128 --max-samples 64 --reference-samples 2048 --json '" + json + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "packets sorted by direction")) << r.output;
  const auto j = nlohmann::json::parse(test::read_file(json));
  std::vector<double> rmse;
  bool sorted = false;
  for (const auto& row : j) {
    if (row.contains("sorted_packets")) sorted = true;
    if (!row.contains("samples") || row.contains("adaptive_tolerance")) continue;
    rmse.push_back(row["rmse"].get<double>());
    EXPECT_GT(row["seconds"].get<double>(), 0.0);
    EXPECT_GT(row["efficiency"].get<double>(), 0.0);
    EXPECT_LT(row["rmse_denoised"].get<double>(), row["rmse"].get<double>()) << row.dump();
  }
  ASSERT_EQ(rmse.size(), 3u);  // 16, 32, 64 samples
  EXPECT_LT(rmse[1], rmse[0]);
  EXPECT_LT(rmse[2], rmse[1]);
  EXPECT_TRUE(sorted);
}

TEST(Cli, TexturesFromABakeFolderWriteTheWholePackage) {
  TempDir dir;
  const std::string bake = (dir / "bake").string(), out = (dir / "tex").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 16").code, 0);
  const std::string small = " --width 128 --spp 8 --bands 6,12,18,24,30,36,42,48,54 --band-width 6";
  CliRun r = lucent("textures '" + bake + "' --out '" + out + "'" + small);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "texture 1: threshold")) << r.output;
  size_t pngs = 0, renders = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "tex" / "textures")) pngs += e.path().extension() == ".png";
  for (const auto& e : std::filesystem::directory_iterator(dir / "tex" / "renders")) renders += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 28u);
  EXPECT_EQ(renders, 28u);
  for (const char* f : {"texture1.png", "texture1.exr", "texture2.png", "texture2.exr", "untextured.png", "contact_sheet.png",
                        "combined.png", "combined.exr", "combined_render.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "tex" / f)) << f;
  // scores.csv: 28 grid rows and the combined texture's; texture 1 is the grid row with the lowest
  // mean Michelson contrast.
  std::istringstream csv(test::read_file(dir / "tex" / "scores.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("name,threshold,gamma,michelson_mean,rms_mean,shading_pattern_index,texture1,texture2", 0), 0u);
  double best = 1e9, best_t = 0, best_g = 0;
  int rows = 0, combined_rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 30u) << line;  // 8 columns + 10 Michelson + 10 RMS + view, lighting
    if (f[0] == "combined_w0.50") {
      ++combined_rows;
      EXPECT_EQ(f[1], "");
      EXPECT_EQ(f[6] + f[7], "00");  // never a winner
      continue;
    }
    ++rows;
    if (std::stod(f[3]) < best) {
      best = std::stod(f[3]);
      best_t = std::stod(f[1]);
      best_g = std::stod(f[2]);
    }
  }
  EXPECT_EQ(rows, 28);
  EXPECT_EQ(combined_rows, 1);
  const auto j = nlohmann::json::parse(test::read_file(dir / "tex" / "selection.json"));
  EXPECT_EQ(j["ao_encoding"]["value"], "srgb");
  EXPECT_EQ(j["combined"]["weight"].get<double>(), 0.5);
  EXPECT_TRUE(j["texture1_by_metric"].contains("rms"));
  EXPECT_EQ(j["texture1"]["threshold"].get<double>(), best_t);
  EXPECT_EQ(j["texture1"]["gamma"].get<double>(), best_g);
  EXPECT_EQ(j["grid"]["candidates"], 28);
  // texture1.png is Eq. 2 with those parameters of the gray levels of the bake's ao.png (linear AO)
  // sRGB-encoded, as a Blender 8-bit PNG bake holds them (the default --ao-encoding), to the byte.
  Result<Image> ao = read_image(dir / "bake" / "ao.png");
  Result<Image> t1 = read_image(dir / "tex" / "texture1.png"), t2 = read_image(dir / "tex" / "texture2.png"),
                tc = read_image(dir / "tex" / "combined.png");
  ASSERT_TRUE(ao.ok() && t1.ok() && t2.ok() && tc.ok());
  ASSERT_EQ(t1->width, ao->width);
  auto srgb = [](double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; };
  for (size_t i = 0; i < ao->pixels.size(); i += 97) {
    const double gray = 255 * srgb(std::clamp(double(ao->pixels[i]), 0.0, 1.0));
    const double expect = std::round(std::min(255.0, (256 - best_t) * std::pow((255 - gray) / 255, 1 / best_g) + best_t));
    EXPECT_NEAR(t1->pixels[i * size_t(t1->channels)] * 255, expect, 0.51) << i;
    // The combined texture: the mean of texture 1's and 2's gray levels (each rounded on its own: within 1).
    const double mean = 0.5 * (t1->pixels[i * size_t(t1->channels)] + t2->pixels[i * size_t(t2->channels)]) * 255;
    EXPECT_NEAR(tc->pixels[i * size_t(tc->channels)] * 255, mean, 1.01) << i;
  }
  // With --ao-encoding linear Eq. 2 gets 255 x AO.
  const std::string lin = (dir / "lin").string();
  ASSERT_EQ(lucent("textures '" + bake + "' --out '" + lin + "' --ao-encoding linear --thresholds 64 --gammas 1.5 --combine -1" + small).code, 0);
  Result<Image> l1 = read_image(dir / "lin" / "texture1.png");
  ASSERT_TRUE(l1.ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "lin" / "combined.png"));
  for (size_t i = 0; i < ao->pixels.size(); i += 97) {
    const double expect = std::round(std::min(255.0, 192 * std::pow(1 - std::clamp(double(ao->pixels[i]), 0.0, 1.0), 1 / 1.5) + 64));
    EXPECT_NEAR(l1->pixels[i * size_t(l1->channels)] * 255, expect, 0.51) << i;
  }
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "bad").string() + "' --ao-encoding gamma" + small).code, 2);
  // An existing package is not overwritten without --overwrite; with it, it is replaced.
  CliRun again = lucent("textures '" + bake + "' --out '" + out + "'" + small);
  EXPECT_EQ(again.code, 2);
  EXPECT_TRUE(has(again, "already exists")) << again.output;
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + out + "' --overwrite --thresholds 128 --gammas 1,2" + small).code, 0);
  std::istringstream csv2(test::read_file(dir / "tex" / "scores.csv"));
  int rows2 = -1;
  while (std::getline(csv2, line)) ++rows2;
  EXPECT_EQ(rows2, 3);  // two candidates and the combined texture
}

TEST(Cli, TexturesOverViewsAndBoothsWriteTheRobustChoice) {
  // --views 2 --lightings diffused,back: four conditions. scores.csv holds each condition's 28
  // rows (and the combined texture's once), robust.csv one row per candidate whose flags mark the
  // lowest mean contrast and the largest mean pattern index, selection.json names them, and
  // texture1.png is the robust (mean) choice.
  TempDir dir;
  const std::string bake = (dir / "bake").string(), out = (dir / "tex").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 16").code, 0);
  const std::string small = " --width 128 --spp 8 --bands 6,12,18,24,30,36,42,48,54 --band-width 6";
  CliRun r = lucent("textures '" + bake + "' --out '" + out + "' --views 2 --lightings diffused,back" + small);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "chosen by the mean over 2 view(s) x 2 lighting(s)")) << r.output;
  for (const char* f : {"robust.csv", "robust_sheet.png", "scores.csv", "texture1.png", "combined.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "tex" / f)) << f;
  std::istringstream csv(test::read_file(dir / "tex" / "scores.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_NE(line.find(",view,lighting"), std::string::npos);
  std::map<std::string, int> per_condition;
  while (std::getline(csv, line)) per_condition[line.substr(line.find_last_of(',', line.rfind(',') - 1) + 1)]++;
  EXPECT_EQ(per_condition["0/2,diffused"], 29);  // 28 and the combined texture
  EXPECT_EQ(per_condition["0/2,back"], 28);
  EXPECT_EQ(per_condition["1/2,diffused"], 28);
  EXPECT_EQ(per_condition["1/2,back"], 28);
  std::istringstream rc(test::read_file(dir / "tex" / "robust.csv"));
  std::getline(rc, line);
  double best_mean = 1e9, best_pattern = -1;
  std::string t1, t2, flagged1, flagged2;
  int rows = 0;
  while (std::getline(rc, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 13u) << line;
    if (std::stod(f[3]) < best_mean) best_mean = std::stod(f[3]), t1 = f[0];
    if (std::stod(f[5]) > best_pattern) best_pattern = std::stod(f[5]), t2 = f[0];
    if (f[8] == "1") flagged1 = f[0];
    if (f[11] == "1") flagged2 = f[0];
  }
  EXPECT_EQ(rows, 28);
  EXPECT_EQ(flagged1, t1);
  EXPECT_EQ(flagged2, t2);
  const auto j = nlohmann::json::parse(test::read_file(dir / "tex" / "selection.json"));
  EXPECT_EQ(j["robust"]["texture1"]["mean"], t1);
  EXPECT_EQ(j["texture1"]["name"], t1);
  EXPECT_EQ(j["robust"]["conditions"].size(), 4u);
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "bad").string() + "' --lightings diffused,noon" + small).code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
  // Blender's Filmic as the view transform, and the camera turned: recorded in selection.json.
  ASSERT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "filmic").string() +
                   "' --view-transform filmic --view-direction 1,0.2,0 --thresholds 64,128 --gammas 1.5" + small).code, 0);
  const auto jf = nlohmann::json::parse(test::read_file(dir / "filmic" / "selection.json"));
  EXPECT_EQ(jf["render"]["view_transform"], "filmic");
  EXPECT_EQ(jf["render"]["view_direction"][0].get<double>(), 1.0);
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "bad").string() + "' --view-transform agx" + small).code, 2);
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "bad").string() + "' --view-direction 0,0,0" + small).code, 2);
}

TEST(Cli, TexturesWithAShadingFamilyScoreEq2OfTheTranslucentShadingToo) {
  // --shading-medium marble: a shading map path-traced per texel (shading.exr, the AO's size, in
  // 0..1), and the grid applied to it as a second family (sss_*), scored beside the AO's: 2 x 4
  // candidates; each sss_ texture is Eq. 2 of the map's sRGB-encoded gray levels.
  TempDir dir;
  const std::string bake = (dir / "bake").string(), out = (dir / "tex").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 16").code, 0);
  const std::string small = " --width 128 --spp 8 --bands 6,12,18,24,30,36,42,48,54 --band-width 6";
  CliRun r = lucent("textures '" + bake + "' --out '" + out + "' --shading-medium marble --shading-res 32 --shading-spp 4 "
                    "--thresholds 64,128 --gammas 1,2" + small);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "shading map: marble")) << r.output;
  size_t pngs = 0, sss = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "tex" / "textures")) {
    pngs += e.path().extension() == ".png";
    sss += e.path().filename().string().rfind("sss_", 0) == 0;
  }
  EXPECT_EQ(pngs, 8u);
  EXPECT_EQ(sss, 4u);
  Result<Image> map = read_image(dir / "tex" / "shading.exr");
  Result<Image> ao = read_image(dir / "bake" / "ao.png");
  Result<Image> t = read_image(dir / "tex" / "textures" / "sss_t064_g2.00.png");
  ASSERT_TRUE(map.ok() && ao.ok() && t.ok());
  EXPECT_EQ(map->width, ao->width);
  double lo = 1, hi = 0;
  auto srgb = [](double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; };
  for (size_t i = 0; i < map->pixels.size(); i += size_t(map->channels) * 13) {
    const double v = map->pixels[i];
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v), hi = std::max(hi, v);
    const double expect = std::round(std::min(255.0, 192 * std::pow(1 - srgb(std::clamp(v, 0.0, 1.0)), 0.5) + 64));
    EXPECT_NEAR(t->pixels[i / size_t(map->channels) * size_t(t->channels)] * 255, expect, 0.51) << i;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(hi - lo, 0.1);  // the shading varies over the object
  std::istringstream csv(test::read_file(dir / "tex" / "scores.csv"));
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 9);  // 8 candidates and the combined texture
  const auto j = nlohmann::json::parse(test::read_file(dir / "tex" / "selection.json"));
  EXPECT_TRUE(j.contains("shading_family"));
  EXPECT_EQ(lucent("textures '" + bake + "' --out '" + (dir / "bad").string() + "' --shading-medium plutonium" + small).code, 2);
}

TEST(Cli, CalibratePrintWritesATileAndTurnsMeasurementsIntoTheExportsCorrection) {
  TempDir dir;
  const std::string tile = (dir / "cal").string();
  CliRun r = lucent("calibrate-print --out '" + tile + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "cal" / "tile" / "tile.3mf"));
  std::istringstream patches(test::read_file(dir / "cal" / "patches.csv"));
  std::string line;
  std::getline(patches, line);
  EXPECT_EQ(line, "patch,level,x0_mm,y0_mm,x1_mm,y1_mm");
  int n = 0;
  while (std::getline(patches, line)) ++n;
  EXPECT_EQ(n, 17);
  // A printer that prints one gray level as it is sent: the correction is the identity.
  std::string csv = "level,reflectance\n";
  for (int g : {1, 64, 128, 192, 255}) {
    const double v = g / 255.0, y = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    csv += std::to_string(g) + "," + std::to_string(y) + "\n";
  }
  test::write_file(dir / "m.csv", csv);
  r = lucent("calibrate-print --measured '" + (dir / "m.csv").string() + "' --out '" + (dir / "cal.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "128 -> 128")) << r.output;
  const std::string bake = (dir / "bake").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 4").code, 0);
  r = lucent("export '" + bake + "' --texture '" + bake + "/ao.png' --out '" + (dir / "pkg").string() +
             "' --format obj --calibration '" + (dir / "cal.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  test::write_file(dir / "bad.csv", "level,L*\n1,5\n64,120\n");
  r = lucent("calibrate-print --measured '" + (dir / "bad.csv").string() + "' --out '" + (dir / "x.json").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "bad.csv:3")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.json"));
}

TEST(Cli, TexturesRefuseBadParametersBeforeWritingAnything) {
  TempDir dir;
  const std::string out = (dir / "tex").string();
  CliRun r = lucent("textures --out '" + out + "' --thresholds 0,64");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "threshold 0")) << r.output;
  r = lucent("textures --out '" + out + "' --gammas 1,-2");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "gamma -2")) << r.output;
  r = lucent("textures --out '" + out + "' --width 256");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "Nyquist")) << r.output;
  r = lucent("textures --out '" + out + "' --gammas 1,x");
  EXPECT_EQ(r.code, 2);
  // A mesh without UVs with an AO texture: nothing to map it with.
  test::write_file(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::write_file(dir / "ao.png", "not an image");
  r = lucent("textures '" + (dir / "tri.obj").string() + "' --ao '" + (dir / "ao.png").string() + "' --out '" + out + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "no UVs")) << r.output;
  r = lucent("textures '" + dir.path().string() + "' --out '" + out + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "not a bake folder")) << r.output;
  // Nothing was left behind: no package, no hidden partial folder.
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) entries += e.path().filename().string()[0] == '.' || e.path().filename() == "tex";
  EXPECT_EQ(entries, 0u);
}

TEST(Cli, ExportWritesOneFolderPerTextureAndRefusesBadInput) {
  TempDir dir;
  const std::string bake = (dir / "bake").string(), out = (dir / "prints").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 4").code, 0);
  const std::string tex = bake + "/ao.png";
  CliRun r = lucent("export '" + bake + "' --texture '" + tex + "' --out '" + out + "' --size-mm 60 --format obj,3mf");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "pre-flight passed")) << r.output;
  const std::filesystem::path f = dir / "prints" / "default_scene_ao";
  for (const char* name : {"default_scene_ao.obj", "default_scene_ao.mtl", "default_scene_ao.png", "default_scene_ao.3mf",
                           "preflight.json", "preflight.txt", "README.txt"})
    EXPECT_TRUE(std::filesystem::exists(f / name)) << name;
  EXPECT_FALSE(std::filesystem::exists(f / "default_scene_ao.glb"));
  const auto j = nlohmann::json::parse(test::read_file(f / "preflight.json"));
  EXPECT_NEAR(std::max({j["size_mm"][0].get<double>(), j["size_mm"][1].get<double>(), j["size_mm"][2].get<double>()}), 60.0, 1e-3);
  EXPECT_TRUE(has(lucent("export --help"), "--min-wall-mm"));
  r = lucent("export '" + bake + "' --texture '" + tex + "' --out '" + out + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "already exists")) << r.output;
  EXPECT_EQ(lucent("export '" + bake + "' --out '" + out + "'").code, 2);  // no --texture
  r = lucent("export '" + bake + "' --texture '" + tex + "' --out '" + out + "' --format stl");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "'stl'")) << r.output;
  r = lucent("export '" + bake + "' --texture '" + (dir / "missing.png").string() + "' --out '" + out + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "missing.png")) << r.output;
}

TEST(Cli, RepairClosesAHoleReportsItAndBakeAndExportRepairToo) {
  TempDir dir;
  // A sphere with a few faces cut out: one hole.
  Mesh m = test::icosphere(1.0f, 3);
  m.indices.erase(m.indices.begin(), m.indices.begin() + 3 * 4);
  std::string obj;
  for (const glm::vec3& v : m.positions) obj += "v " + std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.z) + "\n";
  for (size_t t = 0; t < m.triangle_count(); ++t)
    obj += "f " + std::to_string(m.indices[3 * t] + 1) + " " + std::to_string(m.indices[3 * t + 1] + 1) + " " +
           std::to_string(m.indices[3 * t + 2] + 1) + "\n";
  test::write_file(dir / "holey.obj", obj);
  const std::string holey = (dir / "holey.obj").string();
  CliRun r = lucent("repair '" + holey + "' --out '" + (dir / "fixed.obj").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, ": watertight")) << r.output;
  EXPECT_TRUE(has(r, "filled 1 holes")) << r.output;
  const auto j = nlohmann::json::parse(test::read_file(dir / "fixed.obj.repair.json"));
  EXPECT_EQ(j["holes_filled"], 1);
  EXPECT_EQ(j["before"]["holes"], 1);
  EXPECT_EQ(j["after"]["watertight"], true);
  EXPECT_TRUE(has(lucent("info '" + (dir / "fixed.obj").string() + "'"), "watertight      yes"));
  // Refusals name the file, and nothing is written.
  r = lucent("repair '" + holey + "' --out '" + (dir / "fixed.stl").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "fixed.stl")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "fixed.stl"));
  test::write_file(dir / "broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
  r = lucent("repair '" + (dir / "broken.obj").string() + "' --out '" + (dir / "b.obj").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "broken.obj")) << r.output;
  // The bake repairs first when asked; the export of that bake passes its pre-flight.
  const std::string b = (dir / "b").string(), plain = (dir / "plain").string();
  r = lucent("bake '" + holey + "' --repair --out '" + b + "' --res 128 --samples 4");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "filled 1 holes")) << r.output;
  r = lucent("export '" + b + "' --texture '" + b + "/ao.png' --out '" + (dir / "p").string() + "' --size-mm 60 --format 3mf");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "pre-flight passed")) << r.output;
  // Without: the export refuses the open mesh; with --repair it mends the baked mesh, atlas kept.
  ASSERT_EQ(lucent("bake '" + holey + "' --out '" + plain + "' --res 128 --samples 4").code, 0);
  r = lucent("export '" + plain + "' --texture '" + plain + "/ao.png' --out '" + (dir / "q").string() + "' --size-mm 60 --format 3mf");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "boundary edges in 1 holes")) << r.output;
  r = lucent("export '" + plain + "' --texture '" + plain + "/ao.png' --out '" + (dir / "q").string() +
             "' --size-mm 60 --format 3mf --repair");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "pre-flight passed")) << r.output;
}

TEST(Cli, TablesFromASessionDatabase) {
  TempDir dir;
  const std::string protocol = std::string(LUCENT_SOURCE_DIR) + "/protocols/printed-texture-study.toml";
  for (const char* p : {"t1", "t2", "t3"})
    ASSERT_EQ(lucent("session '" + protocol + "' --participant " + p + " --db '" + (dir / "s.db").string() + "' --simulate 3").code, 0);
  CliRun r = lucent("tables --db '" + (dir / "s.db").string() + "' --out '" + (dir / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "printed-texture-study: 3 participants, 360 responses"));
  EXPECT_TRUE(has(r, "## Table 4. Mean rating per view"));
  for (const char* f : {"table1.csv", "tables.md", "tables.tex", "report.html", "boxplot_dragon.svg", "boxplot_armadillo.png",
                        "psych-ds/dataset_description.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  CliRun md = lucent("tables --db '" + (dir / "s.db").string() + "' --format md --complete-only --out '" + (dir / "md").string() + "'");
  EXPECT_EQ(md.code, 0) << md.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "md/report.html"));
  EXPECT_EQ(lucent("tables --db '" + (dir / "none.db").string() + "'").code, 2);
  EXPECT_EQ(lucent("tables --db '" + (dir / "s.db").string() + "' --format pdf").code, 2);
}

// Every file under `dir` (relative path -> size), hidden ones included.
std::map<std::string, uintmax_t> files_under(const std::filesystem::path& dir) {
  std::map<std::string, uintmax_t> files;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[std::filesystem::relative(e.path(), dir).string()] = e.file_size();
  return files;
}

TEST(Cli, AFullDiskDuringABakeTexturesExportOrSetBuildLeavesWholeFilesOrNone) {
  // Each job runs once freely, then again with the largest file it may write held under half the
  // size of one of its outputs (ulimit -f: the write fails with EFBIG as a full disk's does with
  // ENOSPC, and at the same point in the writer). Each limited run must fail with exit status 1
  // and a message naming a file in its output, and leave no partial or staging file behind:
  // what exists is whole (the size of the free run's file, or a JSON that parses; the bake's
  // files and the texture and print packages appear all together or not at all).
  TempDir dir;
  const std::string bake = (dir / "bake").string();
  ASSERT_EQ(lucent("bake --out '" + bake + "' --res 128 --samples 4").code, 0);
  test::write_file(dir / "tiny.toml", test::kTinySet);
  struct Job {
    const char* name;
    std::string args;       // with OUT for the output folder
    bool all_or_nothing;    // the output folder appears whole or not at all
  };
  const std::vector<Job> jobs = {
      {"bake", "bake --out OUT --res 128 --samples 4", true},
      {"textures", "textures '" + bake + "' --out OUT --width 128 --spp 8 --bands 6,12,18,24,30,36,42,48,54 --band-width 6", true},
      {"export", "export '" + bake + "' --texture '" + bake + "/ao.png' --out OUT --size-mm 60 --format all", true},
      {"set", "stimuli build '" + (dir / "tiny.toml").string() + "' --out OUT", false},
  };
  int limited_runs = 0;
  for (const Job& job : jobs) {
    SCOPED_TRACE(job.name);
    auto args_for = [&](const std::filesystem::path& out) {
      std::string a = job.args;
      a.replace(a.find("OUT"), 3, "'" + out.string() + "'");
      return a;
    };
    const std::filesystem::path free_out = dir / (std::string(job.name) + "-free");
    CliRun free_run = lucent(args_for(free_out));
    ASSERT_EQ(free_run.code, 0) << free_run.output;
    const std::map<std::string, uintmax_t> reference = files_under(free_out);
    ASSERT_FALSE(reference.empty());
    // Limits in 512-byte blocks: none at all, and half of up to six of the outputs' sizes.
    std::set<uintmax_t> sizes;
    for (const auto& [name, size] : reference)
      if (size >= 2048) sizes.insert(size);
    std::vector<uintmax_t> limits{0};
    const std::vector<uintmax_t> sorted(sizes.begin(), sizes.end());
    for (size_t k = 0; k < std::min<size_t>(6, sorted.size()); ++k)
      limits.push_back(sorted[k * sorted.size() / std::min<size_t>(6, sorted.size())] / 2 / 512);
    std::sort(limits.begin(), limits.end());
    limits.erase(std::unique(limits.begin(), limits.end()), limits.end());
    for (const uintmax_t blocks : limits) {
      SCOPED_TRACE("files limited to " + std::to_string(blocks * 512) + " bytes");
      const std::filesystem::path out = dir / (std::string(job.name) + "-" + std::to_string(blocks));
      CliRun r = test::run_command("trap '' XFSZ; ulimit -f " + std::to_string(blocks) + "; '" + LUCENT_BINARY + "' " +
                                   args_for(out));
      ++limited_runs;
      EXPECT_EQ(r.code, 1) << r.output;
      EXPECT_TRUE(has(r, out.string())) << r.output;  // the message names the file
      const std::map<std::string, uintmax_t> left = files_under(out);
      if (job.all_or_nothing) {
        EXPECT_TRUE(left.empty()) << left.size() << " files left, e.g. " << left.begin()->first;
      }
      for (const auto& [name, size] : left) {
        EXPECT_EQ(name.find(".partial-"), std::string::npos) << name;
        EXPECT_EQ(name.find(".staging-"), std::string::npos) << name;
        ASSERT_EQ(reference.count(name), 1u) << name << " is not among the free run's files";
        // Whole: what the set builds around a failed stage differs from the free run's (the
        // overview lacks its thumbnails), so images must read, JSON parse and HTML end; the
        // rest must be the free run's size.
        const std::string ext = std::filesystem::path(name).extension().string();
        if (ext == ".json") {
          EXPECT_TRUE(nlohmann::json::accept(test::read_file(out / name))) << name;
        } else if (ext == ".png" || ext == ".exr") {
          Result<Image> im = read_image(out / name);
          EXPECT_TRUE(im.ok()) << name << ": " << (im.ok() ? "" : im.error().message);
        } else if (ext == ".html") {
          const std::string text = test::read_file(out / name);
          EXPECT_TRUE(text.size() > 8 && text.substr(text.size() - 8) == "</html>\n") << name << " is not whole";
        } else {
          EXPECT_EQ(size, reference.at(name)) << name << " is not whole";
        }
      }
      // Nothing beside the output either (a partial file or staging folder in its parent).
      for (const auto& e : std::filesystem::directory_iterator(dir.path()))
        EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
    }
  }
  std::printf("%d limited runs, each failed cleanly\n", limited_runs);
}

TEST(Cli, AbsurdSizesAreRefusedBeforeAnythingIsAllocatedOrWritten) {
  // A 10^6-texel bake, 10^6-pixel-wide renders and selection renders, a 10^9 mm print: exit 2,
  // the flag and its range named, nothing written.
  TempDir dir;
  const std::string out = (dir / "out").string();
  const struct {
    std::string args, expected;
  } cases[] = {
      {"bake --out '" + out + "' --res 1000000", "--res: 1000000 is out of range (16 to 16384)"},
      {"render --out '" + out + ".png' --width 1000000 --height 10", "--width: 1000000 is out of range (1 to 16384)"},
      {"reference --out '" + out + ".png' --width 1000000", "--width: 1000000 is out of range (1 to 16384)"},
      {"textures --out '" + out + "' --width 1000000", "--width: 1000000 is out of range (16 to 8192)"},
      {"export '" + out + "' --texture '" + out + ".png' --out '" + out + "' --size-mm 1e9", "--size-mm: 1e9 is out of range"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    CliRun r = lucent(c.args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(has(r, c.expected)) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out));
    EXPECT_FALSE(std::filesystem::exists(out + ".png"));
  }
}

TEST(Cli, RenderToAnUnwritablePlaceFailsCleanly) {
  CliRun r = lucent("render --out /proc/lucent-cannot-write-here.png --width 8 --height 8");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(has(r, "lucent-cannot-write-here.png")) << r.output;
}

}  // namespace
}  // namespace lucent

namespace lucent {
namespace {

using test::TempDir;

CliRun lucent_run(const std::string& args) { return test::run_lucent(args); }

TEST(CliReference, WritesTheImageAndItsSidecar) {
  TempDir dir;
  test::write_file(dir / "s.toml", "[medium]\npreset = \"skin1\"\nsize_mm = 30\n[lighting]\npreset = \"front\"\n");
  CliRun r = lucent_run("reference '" + (dir / "s.toml").string() + "' --out '" + (dir / "r.exr").string() +
                        "' --spp 3 --width 40 --height 30");
  ASSERT_EQ(r.code, 0) << r.output;
  Result<Image> img = read_image(dir / "r.exr");
  ASSERT_TRUE(img.ok()) << img.error().message;
  EXPECT_EQ(img->width, 40);
  EXPECT_EQ(img->height, 30);
  double lit = 0, covered = 0;
  for (size_t i = 0; i + 3 < img->pixels.size(); i += 4) {
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(img->pixels[i + size_t(c)]));
    covered += img->pixels[i + 3] > 0.5f;
    lit += img->pixels[i + 1] > 0.0f;
  }
  EXPECT_GT(covered, 100);  // the default scene fills part of the frame
  EXPECT_GT(lit, 0.5 * covered);  // front light reaches most of what the camera sees
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "r.json"));
  EXPECT_EQ(j["spp"], 3);
  EXPECT_EQ(j["medium"]["preset"], "skin1");
  EXPECT_FLOAT_EQ(j["medium"]["size_mm"].get<float>(), 30.0f);
  EXPECT_GT(j["noise_rms_standard_error"].get<double>(), 0.0);
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
}

TEST(CliReference, RefusesBadInputBeforeAnyWork) {
  TempDir dir;
  const std::string out = " --out '" + (dir / "r.png").string() + "'";
  CliRun zero = lucent_run("reference --spp 0" + out);
  EXPECT_EQ(zero.code, 2);
  EXPECT_TRUE(has(zero, "--spp")) << zero.output;
  test::write_file(dir / "g.toml", "\n[medium]\ng = 1\n");
  CliRun g = lucent_run("reference '" + (dir / "g.toml").string() + "'" + out);
  EXPECT_EQ(g.code, 2);
  EXPECT_TRUE(has(g, "g.toml:3: medium.g")) << g.output;
  // An open mesh: named, with its boundary edges.
  test::write_file(dir / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n");
  CliRun open = lucent_run("reference '" + (dir / "open.obj").string() + "'" + out);
  EXPECT_EQ(open.code, 2);
  EXPECT_TRUE(has(open, "open.obj")) << open.output;
  EXPECT_TRUE(has(open, "3 boundary edges")) << open.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "r.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.json"));
}

TEST(CliReference, EffectsAutoRecordsWhatItLeftOut) {
  TempDir dir;
  CliRun r = lucent_run("reference --effects auto --tolerance 0.05 --pilot-spp 4 --spp 2 --width 64 --height 48 --out '" +
                        (dir / "r.exr").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "r.json"));
  ASSERT_TRUE(j.contains("effects"));
  EXPECT_EQ(j["effects"]["mode"], "auto");
  EXPECT_GE(j["effects"]["effects"].size(), 5u);  // orders 1, 2, 4, boundary, shadows, interreflection, environment
  for (const auto& e : j["effects"]["effects"])
    EXPECT_EQ(e["left_out"].get<bool>(), e["contribution"].get<double>() <= 0.05) << e["effect"];
  EXPECT_EQ(lucent_run("reference --effects no-gravity --out '" + (dir / "x.exr").string() + "'").code, 2);
}

// --export-scene writes what the tracer traced, for another renderer (scripts/cycles_reference.py):
// the mesh with its normals, the camera, the lamp, the medium per mesh unit; lucent compare
// measures two renders against each other.
TEST(CliReference, ExportsTheSceneAsTracedAndCompareMeasuresIt) {
  TempDir dir;
  const std::string base = "reference --lighting back --medium skin1 --spp 4 --width 40 --height 30";
  CliRun r = lucent_run(base + " --seed 1 --out '" + (dir / "a.exr").string() + "' --export-scene '" +
                        (dir / "scene.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json sc = nlohmann::json::parse(test::read_file(dir / "scene.json"));
  const nlohmann::json side = nlohmann::json::parse(test::read_file(dir / "a.json"));
  EXPECT_EQ(sc["width"], 40);
  EXPECT_EQ(sc["height"], 30);
  EXPECT_EQ(sc["mesh"], "scene.obj");
  Result<ImportedMesh> m = import_mesh(dir / "scene.obj");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_TRUE(m->report.normals_from_file);
  const glm::vec3 ext = compute_bounds(m->mesh).extent();
  const double mm = side["medium"]["size_mm"].get<double>() / std::max({ext.x, ext.y, ext.z});
  EXPECT_NEAR(sc["medium"]["mm_per_unit"].get<double>(), mm, 1e-4 * mm);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(sc["medium"]["sigma_s_per_unit"][c].get<double>(), side["medium"]["sigma_s_per_mm"][c].get<double>() * mm,
                1e-4 * mm);
    EXPECT_NEAR(sc["medium"]["sigma_a_per_unit"][c].get<double>(), side["medium"]["sigma_a_per_mm"][c].get<double>() * mm,
                1e-4 * mm);
  }
  // The back lamp: unit, behind the object as the camera sees it, irradiance pi L_i.
  glm::vec3 l, eye, target;
  for (int c = 0; c < 3; ++c) {
    l[c] = sc["light"]["direction"][c].get<float>();
    eye[c] = sc["camera"]["eye"][c].get<float>();
    target[c] = sc["camera"]["target"][c].get<float>();
  }
  EXPECT_NEAR(glm::length(l), 1.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(l, glm::normalize(eye - target)), -0.8660254f, 1e-4f);
  EXPECT_NEAR(sc["light"]["irradiance"][1].get<double>(), 3.14159265, 1e-5);

  // An image against itself: scale 1, no error; two seeds: some noise, the same silhouette.
  ASSERT_EQ(lucent_run(base + " --seed 2 --out '" + (dir / "b.exr").string() + "'").code, 0);
  const std::string a = " '" + (dir / "a.exr").string() + "'", b = " '" + (dir / "b.exr").string() + "'";
  ASSERT_EQ(lucent_run("compare" + a + a + " --json '" + (dir / "same.json").string() + "'").code, 0);
  const nlohmann::json same = nlohmann::json::parse(test::read_file(dir / "same.json"));
  EXPECT_NEAR(same["scale"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(same["relative_rmse"].get<double>(), 0.0, 1e-9);
  CliRun ab = lucent_run("compare" + a + b + " --json '" + (dir / "ab.json").string() + "' --sheet '" +
                         (dir / "ab.png").string() + "'");
  ASSERT_EQ(ab.code, 0) << ab.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "ab.json"));
  EXPECT_GT(j["relative_rmse"].get<double>(), 0.0);
  EXPECT_LT(j["relative_rmse"].get<double>(), 2.0);
  EXPECT_NEAR(j["scale"].get<double>(), 1.0, 0.5);
  EXPECT_GT(j["silhouette_iou"].get<double>(), 0.85);  // 4 spp: the edge pixels' coverage is itself sampled
  Result<Image> sheet = read_image(dir / "ab.png");
  ASSERT_TRUE(sheet.ok());
  EXPECT_EQ(sheet->width, 120);

  // Refused, naming the file: a different size, an image without alpha, an environment to export.
  ASSERT_EQ(lucent_run("render --width 20 --height 20 --out '" + (dir / "small.exr").string() + "'").code, 0);
  CliRun size = lucent_run("compare" + a + " '" + (dir / "small.exr").string() + "'");
  EXPECT_EQ(size.code, 2);
  EXPECT_TRUE(has(size, "small.exr")) << size.output;
  Image rgb(40, 30, 3, 0.5f);
  ASSERT_TRUE(write_image(dir / "rgb.png", rgb).ok());
  CliRun ch = lucent_run("compare" + a + " '" + (dir / "rgb.png").string() + "'");
  EXPECT_EQ(ch.code, 2);
  EXPECT_TRUE(has(ch, "rgb.png: 3 channels")) << ch.output;
  CliRun env = lucent_run("reference --spp 1 --width 20 --height 20 --out '" + (dir / "e.exr").string() +
                          "' --export-scene '" + (dir / "e.json").string() + "'");
  EXPECT_EQ(env.code, 2);
  EXPECT_TRUE(has(env, "environment")) << env.output;
}

TEST(CliFit, FitsAllThreeModesAndWritesALoadableStimulus) {
  TempDir dir;
  CliRun r = lucent_run("fit --lighting top --medium skin1 --spp 8 --width 48 --height 36 --pixel-samples 4 "
                        "--max-evaluations 120 --write '" + (dir / "fitted.toml").string() + "' --json '" +
                        (dir / "fit.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "fit.json"));
  ASSERT_EQ(j["fits"].size(), 3u);
  EXPECT_EQ(j["pixel_samples"], 4);
  double best = 1e30;
  for (const auto& f : j["fits"]) {
    EXPECT_LE(f["error_fitted"].get<double>(), f["error_start"].get<double>());
    EXPECT_LE(f["evaluations"].get<int>(), 120);
    best = std::min(best, f["error_fitted"].get<double>());
  }
  const nlohmann::json& tr = j["fits"][2]["fitted"];
  EXPECT_EQ(tr["mode"], "translucent");
  ASSERT_TRUE(tr.contains("boundary_roughness") && tr.contains("back_share"));
  Result<StimulusSpec> fitted = load_stimulus(dir / "fitted.toml");
  ASSERT_TRUE(fitted.ok()) << fitted.error().message;
  EXPECT_EQ(fitted->lighting, LightingPreset::Top);
  // The written stimulus is the best of the three fits, with its own parameters.
  const std::string text = test::read_file(dir / "fitted.toml");
  EXPECT_NE(text.find(std::to_string(best)), std::string::npos) << text;
  if (fitted->material.mode == ward::Mode::Translucent) {
    ASSERT_TRUE(fitted->boundary_roughness.has_value());
    EXPECT_NEAR(*fitted->boundary_roughness, tr["boundary_roughness"].get<double>(), 1e-5);
    EXPECT_NEAR(fitted->back_share, tr["back_share"].get<double>(), 1e-5);
  }
  // The paper's two modes alone.
  CliRun both = lucent_run("fit --fit-mode both --spp 4 --width 32 --height 24 --pixel-samples 1 --max-evaluations 20 --json '" +
                           (dir / "both.json").string() + "'");
  ASSERT_EQ(both.code, 0) << both.output;
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir / "both.json"))["fits"].size(), 2u);
  EXPECT_EQ(lucent_run("fit --fit-mode sideways").code, 2);
}

TEST(CliBenchRender, ListsEveryVariantsFrameTimeAndTheTranslucentRatio) {
  TempDir dir;
  CliRun r = lucent_run("bench render --lighting back --width 64 --height 48 --frames 2 --json '" +
                        (dir / "render.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "render.json"));
  ASSERT_EQ(j["rows"].size(), 1u);
  const nlohmann::json& row = j["rows"][0];
  for (const char* v : {"opaque", "reversed", "opaque+shadows", "translucent"}) {
    ASSERT_TRUE(row["ms"].contains(v)) << v;
    EXPECT_GT(row["ms"][v].get<double>(), 0.0) << v;
  }
  EXPECT_NEAR(row["translucent_over_reversed"].get<double>(),
              row["ms"]["translucent"].get<double>() / row["ms"]["reversed"].get<double>(), 1e-9);
  EXPECT_EQ(row["lighting"], "back");
}

TEST(CliBenchTranslucency, TableShowsErrorFallingWithSamplesBesideTheShader) {
  TempDir dir;
  CliRun r = lucent_run("bench translucency --lighting diffused --media skin1 --width 48 --height 36 "
                        "--reference-spp 64 --max-spp 16 --frames 2 --out '" + dir.path().string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "table.json"));
  std::map<std::string, nlohmann::json> row;
  for (const auto& x : j["rows"]) row[x["method"].get<std::string>()] = x;
  ASSERT_TRUE(row.count("shader opaque (Eq. 6)"));
  ASSERT_TRUE(row.count("shader reversed (Eq. 3/7)"));
  ASSERT_TRUE(row.count("shader translucent") && row.count("translucent, no attenuation"));
  EXPECT_GT(row["shader translucent"]["mask_iou"].get<double>(), 0.9);
  ASSERT_TRUE(row.count("path tracer 1 spp") && row.count("path tracer 16 spp"));
  // The path tracer converges towards its reference: 16 spp is closer than 1 spp.
  EXPECT_LT(row["path tracer 16 spp"]["relative_rmse"].get<double>(), row["path tracer 1 spp"]["relative_rmse"].get<double>());
  // The shader and the path tracer see the same object through the same camera.
  EXPECT_GT(row["shader opaque (Eq. 6)"]["mask_iou"].get<double>(), 0.9);
  EXPECT_GT(row["shader opaque (Eq. 6)"]["ms_per_frame"].get<double>(), 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "sheet.png"));
  // Leaving out scattering beyond one event costs more than the noise of the same spp and seed.
  ASSERT_TRUE(row.count("without scattering beyond 1"));
  EXPECT_GT(row["without scattering beyond 1"]["relative_rmse"].get<double>(),
            row["path tracer 16 spp"]["relative_rmse"].get<double>());
  EXPECT_TRUE(row.count("without environment detail"));
  // Each effect row has its contribution: the unscaled error it adds over the full row's (same
  // spp and seed), the shared noise taken out. Cutting skin1's scattering at one event loses most
  // of its light (the contribution is most of the image), far more than cutting at four.
  const double full = row["path tracer 16 spp"]["unscaled_relative_rmse"].get<double>();
  const double u1 = row["without scattering beyond 1"]["unscaled_relative_rmse"].get<double>();
  ASSERT_TRUE(row["without scattering beyond 1"].contains("contribution"));
  EXPECT_NEAR(row["without scattering beyond 1"]["contribution"].get<double>(), std::sqrt(std::max(0.0, u1 * u1 - full * full)), 1e-9);
  EXPECT_GT(row["without scattering beyond 1"]["contribution"].get<double>(), 0.4);
  EXPECT_GT(row["without scattering beyond 1"]["contribution"].get<double>(),
            row["without scattering beyond 4"]["contribution"].get<double>() + 0.1);
  EXPECT_FALSE(row["path tracer 16 spp"].contains("contribution"));
  EXPECT_FALSE(row.count("without anisotropic phase"));  // the preset is isotropic: nothing to leave out
  EXPECT_FALSE(row.count("translucent, depth map 256"));  // no lamp, so no depth map to size
  // Samples per pixel: 64 cover the silhouette as the reference does, better than the pixel
  // centres. (The image error itself is the model's here, 0.53 under this booth either way: the
  // samples' effect on it shows under the back lamp, README.)
  ASSERT_TRUE(row.count("translucent, 1 sample/pixel") && row.count("translucent, 64 samples/pixel"));
  EXPECT_GT(row["translucent, 64 samples/pixel"]["mask_iou"].get<double>(),
            row["translucent, 1 sample/pixel"]["mask_iou"].get<double>());
}

// --media stimulus: the stimulus file's own medium (here anisotropic), refused where a stimulus has none.
TEST(CliBenchTranslucency, MeasuresAStimulusFilesOwnMedium) {
  TempDir dir;
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/default-forward-back.toml";
  CliRun r = lucent_run("bench translucency '" + ex + "' --lighting back --media stimulus --width 48 --height 36 "
                        "--reference-spp 8 --max-spp 1 --no-effects --frames 1 --out '" + dir.path().string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "table.json"));
  std::map<std::string, nlohmann::json> row;
  for (const auto& x : j["rows"]) row[x["method"].get<std::string>()] = x;
  ASSERT_TRUE(row.count("shader translucent") && row.count("translucent, isotropic"));
  EXPECT_EQ(row["shader translucent"]["medium"], "stimulus");
  // g = 0.8: the lobe changes the image, so the two rows differ.
  EXPECT_NE(row["shader translucent"]["relative_rmse"].get<double>(), row["translucent, isotropic"]["relative_rmse"].get<double>());
  ASSERT_TRUE(row.count("translucent, depth map 256"));  // a lamp: the depth map's sizes are rows
  CliRun none = lucent_run("bench translucency --media stimulus --out '" + dir.path().string() + "'");
  EXPECT_EQ(none.code, 2);
  EXPECT_TRUE(has(none, "has no [medium] section")) << none.output;
}

}  // namespace
}  // namespace lucent
