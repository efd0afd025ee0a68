#include "io/mesh_report.h"

#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

namespace lucent {

std::string guess_units(float d) {
  // Scans are stored in metres (Stanford's bunny: 0.25 m across), normalised to a unit box, or
  // in millimetres (the armadillo: 230 across). Print sizes are 20 to 300 mm.
  if (d < 0.5f) return "metres (diagonal " + std::to_string(d) + "; an object under 0.5 m)";
  if (d <= 10.0f) return "normalised, no unit (diagonal " + std::to_string(d) + "); give a print size";
  if (d <= 2000.0f) return "millimetres (diagonal " + std::to_string(d) + ")";
  return "unknown (diagonal " + std::to_string(d) + " is large for millimetres)";
}

MeshReport make_mesh_report(const std::string& file, const ImportedMesh& imported) {
  MeshReport r;
  r.file = file;
  r.import = imported.report;
  r.vertices = imported.mesh.vertex_count();
  r.triangles = imported.mesh.triangle_count();
  r.submeshes = imported.mesh.submeshes.size();
  r.bounds = compute_bounds(imported.mesh);
  r.units_guess = guess_units(r.bounds.diagonal());
  r.has_normals = imported.mesh.has_normals() && !imported.report.normals_generated;
  r.has_uvs = imported.mesh.has_uvs();
  r.clean_topology = analyze_topology(imported.mesh, imported.report.topology_options);
  r.topology = imported.report.file_topology.value_or(r.clean_topology);
  return r;
}

namespace {
std::string orientation(const Topology& t) {
  if (!t.consistently_oriented()) return "inconsistent (" + std::to_string(t.misoriented_edges) + " edges)";
  if (!t.closed()) return t.signed_volume >= 0 ? "consistent; open mesh, likely outward" : "consistent; open mesh, likely inward";
  return t.signed_volume > 0 ? "outward" : "inward (flipping every face's winding makes it outward)";
}
}  // namespace

std::string format_text(const MeshReport& r) {
  std::ostringstream s;
  const Topology& t = r.topology;
  char buf[256];
  s << r.file << " (" << r.import.format << ")\n";
  s << "  vertices        " << r.vertices;
  if (r.import.vertices_in_file) s << "   (file: " << *r.import.vertices_in_file << ")";
  s << "\n  triangles       " << r.triangles;
  if (r.import.triangles_in_file) s << "   (file: " << *r.import.triangles_in_file << ")";
  s << "\n  submeshes       " << r.submeshes << "\n";
  std::snprintf(buf, sizeof buf, "  bounding box    [%.6g %.6g %.6g] .. [%.6g %.6g %.6g], extent %.6g x %.6g x %.6g\n",
                r.bounds.lo.x, r.bounds.lo.y, r.bounds.lo.z, r.bounds.hi.x, r.bounds.hi.y, r.bounds.hi.z,
                r.bounds.extent().x, r.bounds.extent().y, r.bounds.extent().z);
  s << buf;
  s << "  units (guess)   " << r.units_guess << "\n";
  s << "  normals         " << (r.has_normals ? "from file" : "none in file") << "\n";
  s << "  UV0             " << (r.has_uvs ? "yes" : "no") << "\n";
  s << "  boundary edges  " << t.boundary_edges << " in " << t.boundary_loops << " holes\n";
  s << "  non-manifold    " << t.nonmanifold_edges << " edges\n";
  s << "  components      " << t.components << "\n";
  s << "  orientation     " << orientation(t) << "\n";
  std::snprintf(buf, sizeof buf, "  signed volume   %.6g\n", t.signed_volume);
  s << buf;
  if (auto g = t.genus()) s << "  genus           " << *g << (t.components > 1 ? " (summed over components)" : "") << "\n";
  else s << "  genus           n/a (the mesh is not closed)\n";
  s << "  watertight      " << (t.watertight() ? "yes" : "no") << "\n";
  if (t.duplicate_positions) s << "  duplicates      " << t.duplicate_positions << " vertices share a position with another\n";
  const Topology& c = r.clean_topology;
  if (c.boundary_edges != t.boundary_edges || c.nonmanifold_edges != t.nonmanifold_edges)
    s << "  after cleaning  " << c.boundary_edges << " boundary edges, " << c.nonmanifold_edges
      << " non-manifold edges (dropping degenerate triangles opened the mesh there)\n";
  for (const std::string& n : r.import.notes) s << "  note: " << n << "\n";
  return s.str();
}

std::string format_json(const MeshReport& r) {
  using nlohmann::json;
  const Topology& t = r.topology;
  json j;
  j["file"] = r.file;
  j["format"] = r.import.format;
  j["vertices"] = r.vertices;
  j["triangles"] = r.triangles;
  j["vertices_in_file"] = r.import.vertices_in_file ? json(*r.import.vertices_in_file) : json(nullptr);
  j["triangles_in_file"] = r.import.triangles_in_file ? json(*r.import.triangles_in_file) : json(nullptr);
  j["submeshes"] = r.submeshes;
  j["bounds"] = {{"min", {r.bounds.lo.x, r.bounds.lo.y, r.bounds.lo.z}},
                 {"max", {r.bounds.hi.x, r.bounds.hi.y, r.bounds.hi.z}},
                 {"extent", {r.bounds.extent().x, r.bounds.extent().y, r.bounds.extent().z}},
                 {"diagonal", r.bounds.diagonal()}};
  j["units_guess"] = r.units_guess;
  j["normals_in_file"] = r.has_normals;
  j["uv0"] = r.has_uvs;
  j["boundary_edges"] = t.boundary_edges;
  j["holes"] = t.boundary_loops;
  j["nonmanifold_edges"] = t.nonmanifold_edges;
  j["misoriented_edges"] = t.misoriented_edges;
  j["components"] = t.components;
  j["euler_characteristic"] = t.euler_characteristic;
  j["genus"] = t.genus() ? json(*t.genus()) : json(nullptr);
  j["signed_volume"] = t.signed_volume;
  j["orientation"] = !t.consistently_oriented() ? "inconsistent" : t.signed_volume >= 0 ? "outward" : "inward";
  j["closed"] = t.closed();
  j["watertight"] = t.watertight();
  j["duplicate_positions"] = t.duplicate_positions;
  j["dropped"] = {{"degenerate_triangles", r.import.degenerate_dropped},
                  {"unused_vertices", r.import.unused_dropped},
                  {"point_or_line_primitives", r.import.skipped_primitives}};
  j["flipped"] = r.import.flipped;
  j["after_cleaning"] = {{"boundary_edges", r.clean_topology.boundary_edges},
                         {"nonmanifold_edges", r.clean_topology.nonmanifold_edges},
                         {"watertight", r.clean_topology.watertight()}};
  j["notes"] = r.import.notes;
  return j.dump(2) + "\n";
}

}  // namespace lucent
