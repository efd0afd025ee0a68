#include <chrono>
#include <iostream>

#include "app/cli.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "io/mesh_report.h"

namespace lucent::cli {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int run_demo(const Args& args) {
  const std::filesystem::path out = args.value_or("out", "results/demo");
  Result<RenderSize> size = render_size(args);
  if (!size) return report(size.error());
  if (Status s = ensure_directory(out); !s) return report(s.error());

  std::cout << "lucent demo: built-in default scene -> " << out.string() << "\n";
  auto t0 = std::chrono::steady_clock::now();
  ImportedMesh scene{make_default_scene(), {}};
  scene.report.format = "built-in";
  const MeshReport info = make_mesh_report("default scene", scene);
  if (Status s = write_text_file(out / "info.json", format_json(info)); !s) return report(s.error());
  if (Status s = write_text_file(out / "info.txt", format_text(info)); !s) return report(s.error());
  std::printf("  [1/2] scene     %zu vertices, %zu triangles, watertight %s (%.2f s)\n", info.vertices,
              info.triangles, info.topology.watertight() ? "yes" : "no", seconds_since(t0));

  t0 = std::chrono::steady_clock::now();
  if (Status s = render_to_file(scene.mesh, *size, out / "render.png"); !s) return report(s.error());
  std::printf("  [2/2] render    %s (%dx%d, Lambert, offscreen) (%.2f s)\n", (out / "render.png").c_str(),
              size->width, size->height, seconds_since(t0));
  std::cout << "done.\n";
  return kOk;
}

}  // namespace lucent::cli
