#include <iostream>

#include "app/cli.h"
#include "core/atomic_file.h"
#include "io/mesh_import.h"
#include "io/mesh_report.h"

namespace lucent::cli {

int run_info(const Args& args) {
  const std::string path = args.positional[0];
  ImportOptions opts;
  opts.generate_normals = false;  // report what the file has
  opts.flip_inward = args.flag("flip-inward");
  opts.analyze_file_topology = true;
  Result<ImportedMesh> mesh = import_mesh(path, opts);
  if (!mesh) return report(mesh.error());
  const MeshReport r = make_mesh_report(path, *mesh);
  if (auto json = args.value("json")) {
    if (*json == "-") {
      std::cout << format_json(r);
      return kOk;
    }
    if (Status s = write_text_file(*json, format_json(r)); !s) return report(s.error());
  }
  std::cout << format_text(r);
  return kOk;
}

}  // namespace lucent::cli
