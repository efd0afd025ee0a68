// The study pipeline's stages as functions: bake, textures and export of one geometry, each
// writing its outputs into a folder and reporting through the caller's sinks. Stimulus sets
// (stimulus_set.h) run them with stage keys; `lucent bake`, `lucent textures`, `lucent demo` and
// the app's workspaces call the same functions, so the chain is written once.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bake/baker.h"
#include "core/repair.h"
#include "core/result.h"
#include "textures/package.h"

namespace lucent::study {

// One stage's progress (a phase name and its share done) and cancel.
struct StageControl {
  std::function<void(const char*, double)> progress;
  const std::atomic<bool>* cancel = nullptr;
};

// Where a geometry comes from: a mesh file (inward meshes turned outward; a Z-up file turned Y-up,
// a quarter turn about x, so every later stage sees Y up), or the built-in default scene.
struct MeshSource {
  std::optional<std::filesystem::path> mesh;
  char up = 'y';
  // Repaired after import (core/repair.h): what changed goes into the notes.
  std::optional<RepairOptions> repair;
  std::string name() const { return mesh ? mesh->string() : "default scene"; }
};

struct LoadedMesh {
  Mesh mesh;
  std::vector<std::string> notes;  // the importer's notes (repairs, dropped elements)
};
Result<LoadedMesh> load_mesh(const MeshSource& source);

// Bake: the mesh's AO over a new atlas (Eq. 1), written into `dir` (ao.png, ao.exr, mesh.glb,
// bake.json). `source_label` names the mesh in bake.json (default: the source's name).
Result<bake::BakeResult> bake_stage(Mesh mesh, bake::BakeOptions options, const std::filesystem::path& dir,
                                    const std::string& source_label, const StageControl& control = {});

// Textures: Eq. 2 over the options' grid on `input`'s AO, texture 1 and 2 chosen (§3.3), the
// package written into `dir` (textures/package.h). With `robust` active, chosen over its views
// and lightings (textures::select_robust); the result is then the chosen one.
Result<textures::SelectionResult> textures_stage(const textures::SelectionInput& input, textures::SelectionOptions options,
                                                 const textures::EnvironmentSampler& env, textures::PackageInfo info,
                                                 const std::filesystem::path& dir, const StageControl& control = {},
                                                 const textures::RobustOptions& robust = {});

// Runs `write(dir)` in a staged folder beside `target` and puts it in place when it succeeds, so
// `target` holds the whole new output, its previous one, or nothing; `overwrite` allows replacing.
Status write_staged(const std::filesystem::path& target, bool overwrite,
                    const std::function<Status(const std::filesystem::path&)>& write);

}  // namespace lucent::study
