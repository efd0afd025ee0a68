// Writing a mesh as OBJ (text, with UVs and normals where the mesh has them) or binary little-endian PLY,
// whole or not at all (written beside the target, then renamed).
#pragma once

#include <filesystem>

#include "core/mesh.h"
#include "core/result.h"

namespace lucent {

// The format by extension: .obj or .ply. Anything else is refused, naming the file.
Status write_mesh_file(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace lucent
