#include <chrono>
#include <cstdio>
#include <iostream>

#include "app/cli.h"
#include "core/resources.h"
#include "core/check.h"
#include "app/scene_input.h"
#include "app/progress.h"
#include "study/stages.h"
#include "study/stimulus_set.h"
#include "pathtrace/stimulus_reference.h"
#include "app/textures_run.h"
#include "core/atomic_file.h"
#include "bake/baker.h"
#include "core/default_scene.h"
#include "experiment/session.h"
#include "io/image_io.h"
#include "io/mesh_report.h"
#include "print/package.h"
#include "render/gl_context.h"

namespace lucent::cli {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Pastes images (same size, RGB) into a grid, row by row.
Image contact_sheet(const std::vector<Image>& images, int columns) {
  const int w = images[0].width, h = images[0].height, rows = int((images.size() + size_t(columns) - 1) / size_t(columns));
  Image sheet(w * columns, h * rows, 3, 0.0f);
  for (size_t i = 0; i < images.size(); ++i) {
    const int ox = int(i % size_t(columns)) * w, oy = int(i / size_t(columns)) * h;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) sheet.at(ox + x, oy + y, c) = images[i].at(x, y, c);
  }
  return sheet;
}
}  // namespace

int run_demo(const Args& args) {
  const std::filesystem::path out = args.text("out");
  Result<long> w = args.integer("width", 16, 8192);
  if (!w) return report(w.error());
  Result<long> h = args.integer("height", 16, 8192);
  if (!h) return report(h.error());
  if (Status s = ensure_directory(out); !s) return report(s.error());
  const int stages = 7;

  std::cout << "lucent demo: built-in default scene -> " << out.string() << "\n";
  auto t0 = std::chrono::steady_clock::now();
  ImportedMesh scene{make_default_scene(), {}};
  scene.report.format = "built-in";
  const MeshReport info = make_mesh_report("default scene", scene);
  if (Status s = write_text_file(out / "info.json", format_json(info)); !s) return report(s.error());
  if (Status s = write_text_file(out / "info.txt", format_text(info)); !s) return report(s.error());
  std::printf("  [1/%d] scene     %zu vertices, %zu triangles, watertight %s (%.2f s)\n", stages, info.vertices,
              info.triangles, info.topology.watertight() ? "yes" : "no", seconds_since(t0));

  // Bake: the AO texture of the default scene over its atlas (small, for a quick demo).
  t0 = std::chrono::steady_clock::now();
  {
    bake::BakeOptions bo;
    bo.resolution = 512;
    bo.samples = 64;
    Result<bake::BakeResult> b = study::bake_stage(scene.mesh, bo, out / "bake", "default scene");
    if (!b) return report(b.error());
    std::printf("  [2/%d] bake      %s/bake: ao.png, ao.exr, mesh.glb, bake.json (%d charts, %.0f %% used, %zu texels x %d) "
                "(%.2f s)\n", stages, out.c_str(), b->atlas.charts, 100 * b->atlas.utilization, b->texels, bo.samples,
                seconds_since(t0));
  }

  // Print textures: Eq. 2 over the paper's 28-candidate grid, texture 1 and texture 2.
  t0 = std::chrono::steady_clock::now();
  {
    Args targs;  // the paper's defaults (lucent textures' own); the built-in procedural environment
    targs.options_ = &command("textures").options;
    Result<TextureSetup> setup = texture_setup_from_args(targs);
    if (!setup) return report(setup.error());
    Result<textures::SelectionInput> input = textures::load_selection_input(out / "bake", std::nullopt);
    if (!input) return report(input.error());
    input->mesh_source = "default scene";
    Result<StagedFolder> staged = StagedFolder::begin(out / "textures", true);
    if (!staged) return report(staged.error());
    textures::SelectionResult r;
    if (Status s = run_texture_selection(*setup, std::move(input).value(), staged->dir(), &r); !s)
      return report(staged->named(s.error()));
    if (Status s = staged->commit(); !s) return report(s.error());
    const textures::Eq2Params &p1 = r.candidates[r.texture1].params, &p2 = r.candidates[r.texture2].params;
    std::printf("  [3/%d] textures  %s/textures: 28 candidates, texture 1 (t %g, gamma %g), texture 2 (t %g, gamma %g), "
                "contact_sheet.png (%.2f s)\n", stages, out.c_str(), p1.threshold, p1.gamma, p2.threshold, p2.gamma,
                seconds_since(t0));
  }

  // Export: the default scene with texture 1 and texture 2, for full-colour printers.
  t0 = std::chrono::steady_clock::now();
  {
    print::ExportOptions eo;
    eo.overwrite = true;  // the demo's own output, made anew each run
    std::string names;
    for (const char* t : {"texture1.png", "texture2.png"}) {
      Result<print::ExportInput> in = print::load_export_input(out / "bake", out / "textures" / t);
      if (!in) return report(in.error());
      Result<print::ExportResult> r = print::export_package(*in, eo, out / "export");
      if (!r) return report(r.error());
      names += (names.empty() ? "" : ", ") + r->folder.filename().string();
    }
    std::printf("  [4/%d] export    %s/export: %s (OBJ, WRL, 3MF, GLB at 100 mm, pre-flight passed) (%.2f s)\n", stages,
                out.c_str(), names.c_str(), seconds_since(t0));
  }

  // Stimuli: opaque and reversed, under the diffused and the back booth.
  t0 = std::chrono::steady_clock::now();
  Result<std::unique_ptr<GlContext>> ctx = create_offscreen_context();
  if (!ctx) return report(ctx.error());
  StimulusRenderer renderer;
  LoadedStimulus stim;
  stim.mesh = std::make_shared<Mesh>(scene.mesh);
  std::vector<Image> tiles;
  for (LightingPreset preset : {LightingPreset::Diffused, LightingPreset::Back})
    for (ward::Mode mode : {ward::Mode::Opaque, ward::Mode::Reversed}) {
      stim.spec = StimulusSpec{};
      stim.spec.width = int(*w);
      stim.spec.height = int(*h);
      stim.spec.lighting = preset;
      stim.spec.material.mode = mode;
      stim.spec.exposure = -0.7f;  // Eq. 7 puts the back-lit reversed object near 1: keep it off the clip
      stim.spec.name = std::string("stimulus_") + preset_name(preset) + (mode == ward::Mode::Opaque ? "_opaque" : "_reversed");
      const std::filesystem::path file = out / (stim.spec.name + ".png");
      if (Status s = render_stimulus_to_file(renderer, stim, file); !s) return report(s.error());
      Result<Image> img = read_image(file);
      if (!img) return report(img.error());
      tiles.push_back(std::move(img).value());
      if (mode != ward::Mode::Reversed) continue;
      // The physics beside the shader: the path-traced reference of the same stimulus in marble.
      LoadedStimulus ref_stim = stim;
      ref_stim.spec.name = std::string("reference_") + preset_name(preset);
      ref_stim.spec.medium = LUCENT_VALUE(medium_preset("marble"));
      Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(ref_stim);
      if (!ref) return report(ref.error());
      Result<std::unique_ptr<pathtrace::PathTracer>> pt = pathtrace::PathTracer::build(ref->scene, ref->options, "the default scene");
      if (!pt) return report(pt.error());
      pathtrace::Accumulator acc(ref_stim.spec.width, ref_stim.spec.height);
      if (Status s = (*pt)->render(acc, 0, 8); !s) return report(s.error());
      const std::filesystem::path ref_file = out / (ref_stim.spec.name + ".png");
      if (Status s = write_stimulus_image(ref_file, acc.image(), ref_stim.spec.exposure); !s) return report(s.error());
      Result<Image> ref_img = read_image(ref_file);
      if (!ref_img) return report(ref_img.error());
      tiles.push_back(std::move(ref_img).value());
    }
  if (Status s = write_image(out / "stimuli.png", contact_sheet(tiles, 3)); !s) return report(s.error());
  std::printf("  [5/%d] stimuli   4 renders, 2 path-traced references (marble, 8 spp) + stimuli.png (rows: diffused, "
              "back; columns: opaque, reversed, path-traced) (%.2f s)\n",
              stages, seconds_since(t0));
  // Sessions: the shipped 2023 protocol run by simulated observers (stored as simulated).
  t0 = std::chrono::steady_clock::now();
  const std::filesystem::path protocol_file = find_resource(args.text("protocol"));
  Result<experiment::Protocol> protocol = experiment::load_protocol(protocol_file);
  if (!protocol) return report(protocol.error());
  const std::filesystem::path db = out / "sessions.db";
  for (const char* f : {"sessions.db", "sessions.db-wal", "sessions.db-shm"}) {
    std::error_code ec;
    std::filesystem::remove(out / f, ec);  // the demo's own simulated data, made anew each run
  }
  Result<std::unique_ptr<experiment::Store>> store = experiment::Store::open(db);
  if (!store) return report(store.error());
  const int observers = 8;
  for (int i = 0; i < observers; ++i) {
    char id[16];
    std::snprintf(id, sizeof id, "sim%02d", i + 1);
    Result<experiment::SessionRecord> rec = (*store)->open_session(*protocol, id, "simulated", false);
    if (!rec) return report(rec.error());
    experiment::SessionRunner runner(*protocol, **store, std::move(rec).value());
    while (runner.stage() != experiment::Stage::Finished) {
      Status s = runner.stage() == experiment::Stage::Trial
                     ? runner.rate(experiment::simulated_rating(*protocol, *runner.current(), 1000 + uint64_t(i)), 900.0)
                     : runner.next();
      if (!s) return report(s.error());
    }
  }
  Result<int64_t> n = (*store)->count_responses();
  if (!n) return report(n.error());
  std::printf("  [6/%d] sessions  %d simulated observers x %zu trials of %s -> %s (%lld responses) (%.2f s)\n",
              stages, observers, protocol->trials_per_participant(), protocol->name.c_str(), db.c_str(),
              static_cast<long long>(*n), seconds_since(t0));
  // The same stages as a stimulus set (stimuli/default.toml): hashed, rebuilt only where changed.
  t0 = std::chrono::steady_clock::now();
  {
    const std::filesystem::path set_file = find_resource(args.text("set"));
    Result<study::SetSpec> set = study::load_set(set_file, std::nullopt);
    if (!set) return report(set.error());
    std::printf("  [7/%d] set       %s -> %s/set:\n", stages, set_file.c_str(), out.c_str());
    ProgressBar bar;
    const study::BuildSummary b = study::build_set(*set, out / "set", console_build_control<study::BuildControl>(bar));
    if (!b.failures.empty()) return report(Error::runtime("stimulus set: " + b.failures.front()));
    std::printf("  [7/%d] set       %zu stages built, %zu up to date: overview.png, index.html, manifest.json (%.2f s)\n",
                stages, b.built, b.cached, seconds_since(t0));
  }
  std::cout << "done.\n";
  return kOk;
}

}  // namespace lucent::cli
