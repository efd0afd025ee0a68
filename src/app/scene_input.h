// Helpers the commands share: stimuli from the command line, rendering them to files.
#pragma once

#include <filesystem>
#include <vector>

#include "app/cli.h"
#include "render/stimulus_file.h"
#include "render/stimulus_renderer.h"

namespace lucent::cli {

// The stimuli a command names: STIMULUS.toml files and MESH files, or none (the default scene), with
// the command line's material, lighting and size options applied on top.
Result<std::vector<StimulusSpec>> stimuli_from_args(const Args& args);

// A mesh file imported (inward meshes turned outward), or the built-in default scene for "".
Result<Mesh> mesh_or_default_scene(const std::string& path);

// The options every rendering command takes.
std::vector<Option> stimulus_options();

}  // namespace lucent::cli
