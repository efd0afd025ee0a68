// Lucent's own OBJ reader (io/obj_import.cpp), used by read_with_assimp for .obj files after
// their scan: fills `out.mesh` and the report's skipped primitives.
#pragma once

#include <filesystem>

#include "core/result.h"
#include "io/mesh_import.h"

namespace lucent {

Status read_obj(const std::filesystem::path& path, ImportedMesh& out);

}  // namespace lucent
