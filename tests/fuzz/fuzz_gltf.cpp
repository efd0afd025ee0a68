// The glTF importer: the first byte picks .glb or .gltf, the rest is the file.
#include "fuzz_support.h"
#include "io/mesh_import.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  int choice = 0;
  if (!lucent::fuzz::pick(data, size, 2, choice)) return 0;
  (void)lucent::import_mesh(lucent::fuzz::input_file(data, size, choice ? ".gltf" : ".glb"));
  return 0;
}
