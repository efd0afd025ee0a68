// `lucent repair`: a scan made printable (weld, slivers, duplicates, pinch points, holes,
// orientation), with what changed said in text and JSON.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "app/cli.h"
#include "bake/baker.h"
#include "core/atomic_file.h"
#include "core/repair.h"
#include "io/mesh_import.h"
#include "io/mesh_write.h"
#include "print/thicken.h"

namespace lucent::cli {

Result<RepairOptions> repair_options(const Args& args) {
  RepairOptions o;
  Result<long> holes = args.integer("max-hole", 1, 100000000);
  if (!holes) return holes.error();
  o.max_hole_edges = size_t(*holes);
  Result<double> weld = args.number("weld-tolerance", 0.0, 0.01);
  if (!weld) return weld.error();
  o.weld_tolerance = *weld;
  o.split_pinches = !args.flag("keep-pinches");
  return o;
}

Result<std::string> thicken_for_print(const Args& args, Mesh& mesh) {
  Result<double> size = args.number("size-mm", 1e-3, 1e5), wall = args.number("min-wall-mm", 0, 1e3);
  if (!size) return size.error();
  if (!wall) return wall.error();
  const glm::vec3 e = compute_bounds(mesh).extent();
  const double longest = std::max({double(e.x), double(e.y), double(e.z)});
  if (!(longest > 0) || *wall <= 0) return std::string();
  Result<print::ThickenReport> t = print::thicken_thin_walls(mesh, *size / longest, *wall);
  if (!t) return t.error();
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "  thin walls at %.0f mm (under %.2f mm): %zu places before (thinnest %.4f mm), %zu after (thinnest %.4f "
                "mm); %zu vertices moved in %d round(s)\n",
                *size, *wall, t->thin_before, t->thinnest_before_mm, t->thin_after, t->thinnest_after_mm, t->vertices_moved,
                t->rounds);
  std::string text = buf;
  if (t->thin_before && t->rounds == 0)
    text += "  note: pushing the walls apart did not make fewer thin places (features thinner than the printer builds "
            "at this size, not defects): the mesh was left as it was; print it larger or let the printer's software judge\n";
  return text;
}

int run_repair(const Args& args) {
  const std::filesystem::path in = args.positional[0];
  auto out = args.value("out");
  if (!out) return report(Error::bad_input("--out FIXED.obj|.ply|.glb is required"));
  Result<RepairOptions> o = repair_options(args);
  if (!o) return report(o.error());
  ImportOptions io;
  io.generate_normals = false;
  Result<ImportedMesh> m = import_mesh(in, io);
  if (!m) return report(m.error());
  o->keep_uvs = m->mesh.has_uvs();
  RepairReport r;
  Result<Mesh> fixed = repair_mesh(m->mesh, *o, r);
  if (!fixed) return report(Error::bad_input(in.string() + ": " + fixed.error().message));
  // Walls thinner than the printer builds at the print size, pushed apart.
  std::string thick;
  if (!args.flag("no-thicken")) {
    Result<std::string> t = thicken_for_print(args, *fixed);
    if (!t) return report(Error::bad_input(in.string() + ": " + t.error().message));
    thick = *t;
  }
  const std::filesystem::path outp(*out);
  std::string ext = outp.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  Status s = ext == ".glb" ? write_atomically(outp, [&](const std::filesystem::path& tmp) { return bake::write_glb(*fixed, tmp); })
                           : write_mesh_file(outp, *fixed);
  if (!s) return report(s.error());
  const std::filesystem::path json = args.value("report") ? std::filesystem::path(*args.value("report"))
                                                          : std::filesystem::path(outp.string() + ".repair.json");
  if (Status js = write_text_file(json, format_repair_json(r, in.string())); !js) return report(js.error());
  std::cout << format_repair_text(r, in.string()) << thick << "wrote " << outp.string() << " and " << json.string() << "\n";
  return kOk;
}

}  // namespace lucent::cli
