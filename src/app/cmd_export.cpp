// `lucent export`: textured meshes for full-colour printers.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "app/cli.h"
#include "core/repair.h"
#include "core/atomic_file.h"
#include "print/calibration.h"
#include "print/package.h"

namespace lucent::cli {

int run_export(const Args& args) {
  auto out = args.value("out");
  if (!out) return report(Error::bad_input("--out DIR is required"));
  auto textures = args.value("texture");
  if (!textures) return report(Error::bad_input("--texture PNG is required (a comma-separated list gives one sample each)"));
  print::ExportOptions o;
  Result<std::vector<print::Format>> formats = print::parse_formats(args.text("format"));
  if (!formats) return report(formats.error());
  o.formats = *formats;
  Result<double> size = args.number("size-mm", 1e-3, 1e5), wall = args.number("min-wall-mm", 0, 1e3);
  if (!size) return report(size.error());
  if (!wall) return report(wall.error());
  o.size_mm = *size;
  o.preflight.min_wall_mm = *wall;
  const std::string up = args.text("up");
  if (up != "y" && up != "z") return report(Error::bad_input("--up must be y or z"));
  o.up = up[0];
  o.force = args.flag("force");
  if (auto title = args.value("title")) o.title = *title;
  o.designer = args.text("designer");
  o.overwrite = args.flag("overwrite");
  if (auto cal = args.value("calibration")) {
    Result<print::Calibration> c = print::read_calibration(*cal);
    if (!c) return report(c.error());
    o.calibration = std::move(c).value();
  }
  std::stringstream list(*textures);
  std::vector<std::string> files;
  for (std::string t; std::getline(list, t, ',');) files.push_back(t);
  if (auto name = args.value("name")) {
    if (files.size() > 1) return report(Error::bad_input("--name names one sample; give one --texture with it"));
    o.name = *name;
  }
  for (const std::string& t : files) {
    Result<print::ExportInput> in = print::load_export_input(args.positional[0], t);
    if (!in) return report(in.error());
    if (args.flag("repair")) {
      // The baked mesh repaired with its atlas kept per corner; a filled hole takes its rim's UVs.
      Result<RepairOptions> ro = repair_options(args);
      if (!ro) return report(ro.error());
      ro->keep_uvs = true;
      RepairReport rr;
      Result<Mesh> fixed = repair_mesh(in->mesh, *ro, rr);
      if (!fixed) return report(Error::bad_input(in->mesh_source + ": " + fixed.error().message));
      in->mesh = std::move(fixed).value();
      std::fputs(format_repair_text(rr, in->mesh_source).c_str(), stdout);
      Result<std::string> thick = thicken_for_print(args, in->mesh);
      if (!thick) return report(Error::bad_input(in->mesh_source + ": " + thick.error().message));
      std::fputs(thick->c_str(), stdout);
    }
    Result<print::ExportResult> r = print::export_package(*in, o, *out);
    if (!r) return report(r.error());
    std::printf("exported %s: %.1f x %.1f x %.1f mm, %.1f texels/mm, %s%s\n", r->folder.c_str(), double(r->size_mm.x),
                double(r->size_mm.y), double(r->size_mm.z), r->texels_per_mm,
                r->preflight.printable() ? "pre-flight passed" : "NOT printable (forced)", "");
    for (const std::string& p : r->preflight.problems()) std::printf("  problem: %s\n", p.c_str());
  }
  return kOk;
}

int run_calibrate_print(const Args& args) {
  auto out = args.value("out");
  if (!out) return report(Error::bad_input("--out is required (the tile's folder, or the calibration file with --measured)"));
  if (auto measured = args.value("measured")) {
    Result<print::Calibration> c = print::calibration_from_measurements(*measured);
    if (!c) return report(c.error());
    if (Status s = print::write_calibration(*c, *out); !s) return report(s.error());
    std::printf("calibration from %zu patches -> %s (lut: 64 -> %d, 128 -> %d, 192 -> %d)\n", c->levels.size(), out->c_str(),
                c->lut[64], c->lut[128], c->lut[192]);
    return kOk;
  }
  std::vector<int> levels;
  {
    std::stringstream ls(args.text("levels"));
    for (std::string item; std::getline(ls, item, ',');) {
      char* end = nullptr;
      const long g = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end != '\0') return report(Error::bad_input("--levels: '" + item + "' is not a whole number"));
      levels.push_back(int(g));
    }
  }
  Result<double> patch = args.number("patch-mm", 1.0, 100.0);
  if (!patch) return report(patch.error());
  Result<print::CalibrationTile> tile = print::make_calibration_tile(levels, float(*patch));
  if (!tile) return report(tile.error());
  print::ExportInput in;
  in.mesh = tile->mesh;
  in.texture = tile->texture;
  in.geometry_name = "calibration";
  in.texture_name = "tile";
  in.mesh_source = "calibration tile";
  in.texture_source = "gray levels " + args.text("levels");
  print::ExportOptions o;
  o.size_mm = double(*patch) * std::max(tile->cols, tile->rows);
  o.up = 'z';
  o.name = "tile";
  o.overwrite = args.flag("overwrite");
  o.title = "Lucent gray-ramp calibration tile";
  Result<print::ExportResult> r = print::export_package(in, o, *out);
  if (!r) return report(r.error());
  if (Status s = write_text_file(std::filesystem::path(*out) / "patches.csv", print::patches_csv(*tile, float(*patch))); !s)
    return report(s.error());
  std::printf("calibration tile: %zu patches of %g mm (%d x %d) -> %s; patches.csv lists each patch's level and place\n",
              levels.size(), *patch, tile->cols, tile->rows, r->folder.c_str());
  return kOk;
}

}  // namespace lucent::cli
