// Helpers the commands share: the mesh a command works on, the image size it renders at.
#pragma once

#include <filesystem>

#include "app/cli.h"
#include "core/default_scene.h"
#include "io/mesh_import.h"
#include "render/lambert_renderer.h"

namespace lucent::cli {

// The mesh named by the first positional argument, or the built-in default scene.
Result<ImportedMesh> load_scene(const Args& args);
Result<RenderSize> render_size(const Args& args);
Status render_to_file(const Mesh& mesh, RenderSize size, const std::filesystem::path& out);

}  // namespace lucent::cli
