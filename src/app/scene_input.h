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

// Renders one loaded stimulus with `renderer` (a current GL context is needed) and writes it:
// .exr as linear float RGBA, anything else through the display transform as 8-bit sRGB.
Status render_stimulus_to_file(StimulusRenderer& renderer, const LoadedStimulus& stim,
                               const std::filesystem::path& out);

// Writes a linear RGBA render: .exr as it is (float), anything else through the display transform
// (exposure in stops) as 8-bit sRGB RGB. Atomic.
Status write_stimulus_image(const std::filesystem::path& out, const Image& linear_rgba, float exposure);

// A mesh file imported (inward meshes turned outward), or the built-in default scene for "".
Result<Mesh> mesh_or_default_scene(const std::string& path);

// The options every rendering command takes.
std::vector<Option> stimulus_options();

}  // namespace lucent::cli
