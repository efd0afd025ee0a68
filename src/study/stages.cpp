#include "study/stages.h"

#include "core/atomic_file.h"
#include "core/default_scene.h"
#include "io/mesh_import.h"
#include "raytrace/ray_scene.h"

namespace lucent::study {

Result<LoadedMesh> load_mesh(const MeshSource& source) {
  LoadedMesh out;
  if (source.mesh) {
    Result<ImportedMesh> m = import_mesh(*source.mesh, {.flip_inward = true});
    if (!m) return m.error();
    out.mesh = std::move(m->mesh);
    out.notes = m->report.notes;
  } else {
    out.mesh = make_default_scene();
  }
  if (source.repair) {
    RepairReport rr;
    Result<Mesh> fixed = repair_mesh(out.mesh, *source.repair, rr);
    if (!fixed) return Error::bad_input(source.name() + ": " + fixed.error().message);
    out.mesh = std::move(fixed).value();
    compute_smooth_normals(out.mesh);
    std::string text = format_repair_text(rr, source.name());
    for (size_t at = 0; at < text.size();) {
      const size_t nl = text.find('\n', at);
      std::string line = text.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
      while (!line.empty() && line.front() == ' ') line.erase(0, 1);
      if (line.rfind("note: ", 0) == 0) line.erase(0, 6);
      if (!line.empty()) out.notes.push_back(line);
      if (nl == std::string::npos) break;
      at = nl + 1;
    }
  }
  if (source.up == 'z') {
    for (glm::vec3& p : out.mesh.positions) p = glm::vec3(p.x, p.z, -p.y);
    for (glm::vec3& n : out.mesh.normals) n = glm::vec3(n.x, n.z, -n.y);
  }
  return out;
}

Result<bake::BakeResult> bake_stage(Mesh mesh, bake::BakeOptions options, const std::filesystem::path& dir,
                                    const std::string& source_label, const StageControl& control) {
  if (control.progress) options.progress = control.progress;
  if (control.cancel) options.cancel = control.cancel;
  Result<bake::BakeResult> b = bake::bake_ao(std::move(mesh), options);
  if (control.progress) control.progress("done", 1);
  if (!b) return b.error();
  if (Status s = bake::write_bake(*b, options, dir, source_label); !s) return s.error();
  return b;
}

Result<textures::SelectionResult> textures_stage(const textures::SelectionInput& input, textures::SelectionOptions options,
                                                 const textures::EnvironmentSampler& env, textures::PackageInfo info,
                                                 const std::filesystem::path& dir, const StageControl& control,
                                                 const textures::RobustOptions& robust) {
  if (control.progress) options.progress = control.progress;
  if (control.cancel) options.cancel = control.cancel;
  Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(input.mesh);
  if (!scene) return scene.error();
  info.mesh_source = input.mesh_source;
  info.ao_source = input.ao_source;
  if (robust.active()) {
    Result<textures::RobustResult> rr = textures::select_robust(**scene, input.mesh, input.ao, input.ao_source, env, options,
                                                                robust.views, robust.lightings, robust.rule);
    if (control.progress) control.progress("done", 1);
    if (!rr) return rr.error();
    if (Status s = textures::write_selection(rr->chosen, input.ao, options, info, dir, &*rr); !s) return s.error();
    return std::move(rr->chosen);
  }
  Result<textures::SelectionResult> r = textures::select_textures(**scene, input.mesh, input.ao, input.ao_source, env, options);
  if (control.progress) control.progress("done", 1);
  if (!r) return r.error();
  if (Status s = textures::write_selection(*r, input.ao, options, info, dir); !s) return s.error();
  return r;
}

Status write_staged(const std::filesystem::path& target, bool overwrite,
                    const std::function<Status(const std::filesystem::path&)>& write) {
  Result<StagedFolder> staged = StagedFolder::begin(target, overwrite);
  if (!staged) return staged.error();
  if (Status s = write(staged->dir()); !s) return staged->named(s.error());
  return staged->commit();
}

}  // namespace lucent::study
