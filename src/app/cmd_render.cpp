#include <iostream>

#include "app/cli.h"
#include "app/scene_input.h"
#include "io/image_io.h"
#include "render/lambert_renderer.h"

namespace lucent::cli {

Result<ImportedMesh> load_scene(const Args& args) {
  if (args.positional.empty()) {
    ImportedMesh m{make_default_scene(), {}};
    m.report.format = "built-in";
    return m;
  }
  ImportOptions opts;
  opts.flip_inward = args.flag("flip-inward");
  return import_mesh(args.positional[0], opts);
}

Result<RenderSize> render_size(const Args& args) {
  Result<long> w = args.integer("width", 800, 1, 16384);
  if (!w) return w.error();
  Result<long> h = args.integer("height", 600, 1, 16384);
  if (!h) return h.error();
  return RenderSize{int(*w), int(*h)};
}

Status render_to_file(const Mesh& mesh, RenderSize size, const std::filesystem::path& out) {
  const Camera cam = frame_bounds(compute_bounds(mesh), float(size.width) / float(size.height));
  Result<Image> img = render_lambert_offscreen(mesh, cam, LambertParams{}, size);
  if (!img) return img.error();
  return write_image(out, *img, PixelFormat::UInt8);
}

int run_render(const Args& args) {
  auto out = args.value("out");
  if (!out) {
    std::cerr << "lucent render: --out IMAGE is required\n";
    return kBadUsage;
  }
  Result<RenderSize> size = render_size(args);
  if (!size) return report(size.error());
  Result<ImportedMesh> mesh = load_scene(args);
  if (!mesh) return report(mesh.error());
  if (Status s = render_to_file(mesh->mesh, *size, *out); !s) return report(s.error());
  std::cout << "wrote " << *out << " (" << size->width << "x" << size->height << ")\n";
  return kOk;
}

}  // namespace lucent::cli
