// The OBJ, PLY and STL importers (Assimp, with Lucent's own scans of the files before it): the
// first byte picks the format, the rest is the file.
#include "fuzz_support.h"
#include "io/mesh_import.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kExt[] = {".obj", ".ply", ".stl"};
  int choice = 0;
  if (!lucent::fuzz::pick(data, size, 3, choice)) return 0;
  (void)lucent::import_mesh(lucent::fuzz::input_file(data, size, kExt[choice]), {.analyze_file_topology = true});
  return 0;
}
