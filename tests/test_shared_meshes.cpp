// Every Stanford scan in ../shared/data/meshes imports with its quirks, and `lucent info`'s
// report matches the counts in ../shared/data/README.md. Needs the shared data (skips without it,
// fails without it under LUCENT_REQUIRE_DATA=1).
#include <gtest/gtest.h>

#include <optional>

#include "io/mesh_import.h"
#include "io/mesh_report.h"
#include "test_support.h"

namespace lucent {
namespace {

struct Expected {
  const char* file;
  size_t vertices_in_file, triangles;
  size_t boundary_edges, nonmanifold_edges, unused_vertices;
  std::optional<size_t> holes;  // where the README's loop count is unambiguous (manifold)
  std::optional<long> genus;    // closed meshes
  const char* orientation;      // "outward" or "inward"
  bool normals;
  size_t duplicate_positions;
};

// From ../shared/data/README.md. The two non-manifold Stanford res files say "7 loops" and
// "6 loops" without saying how loops were traced through non-manifold vertices; Lucent's
// boundary walk is tested on known answers in test_mesh_core instead.
const Expected kMeshes[] = {
    {"bunny/stanford-bunny.obj", 35947, 69451, 223, 0, 1113, 5, std::nullopt, "outward", false, 0},
    {"bunny/bunny_watertight.obj", 34817, 69630, 0, 0, 0, 0, 0, "outward", false, 0},
    {"bunny/bunny_watertight_lowres.obj", 1502, 3000, 0, 0, 0, 0, 0, "outward", false, 0},
    {"bunny/bun_zipper_res3.ply", 1889, 3851, 60, 141, 2, std::nullopt, std::nullopt, "outward", false, 0},
    {"bunny/bun_zipper_res4.ply", 453, 948, 26, 70, 0, std::nullopt, std::nullopt, "outward", false, 0},
    {"dragon/dragon_100k_watertight.ply", 50000, 100000, 0, 0, 0, 0, 1, "outward", true, 0},
    {"dragon/dragon_20k_watertight.obj", 10000, 20000, 0, 0, 0, 0, 1, "inward", false, 0},
    {"buddha/happy_buddha_54k.obj", 26986, 54384, 0, 0, 0, 0, 104, "outward", true, 32},
    {"buddha/happy_buddha_20k_watertight.obj", 9990, 20000, 0, 0, 0, 0, 6, "inward", false, 0},
    {"armadillo/armadillo_50k.obj", 25002, 50000, 0, 0, 0, 0, 0, "outward", false, 0},
    {"armadillo/armadillo_12k.obj", 6002, 12000, 0, 0, 0, 0, 0, "outward", false, 0},
};

void PrintTo(const Expected& e, std::ostream* os) { *os << e.file; }

class SharedMesh : public ::testing::TestWithParam<Expected> {};

TEST_P(SharedMesh, ReportMatchesTheDataReadme) {
  LUCENT_NEED_DATA(data);
  const Expected& e = GetParam();
  const std::filesystem::path file = data / "meshes" / e.file;
  ImportOptions opts;
  opts.generate_normals = false;
  opts.analyze_file_topology = true;
  Result<ImportedMesh> r = import_mesh(file, opts);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const MeshReport rep = make_mesh_report(file.string(), *r);
  const Topology& t = rep.topology;
  ASSERT_TRUE(rep.import.vertices_in_file.has_value());
  EXPECT_EQ(*rep.import.vertices_in_file, e.vertices_in_file);
  EXPECT_EQ(*rep.import.triangles_in_file, e.triangles);
  EXPECT_EQ(rep.import.unused_dropped, e.unused_vertices);
  EXPECT_EQ(rep.vertices, e.vertices_in_file - e.unused_vertices);
  EXPECT_EQ(t.boundary_edges, e.boundary_edges);
  EXPECT_EQ(t.nonmanifold_edges, e.nonmanifold_edges);
  EXPECT_EQ(t.misoriented_edges, 0u);
  EXPECT_EQ(t.duplicate_positions, e.duplicate_positions);
  if (e.holes) {
    EXPECT_EQ(t.boundary_loops, *e.holes);
  }
  if (e.genus) {
    ASSERT_TRUE(t.genus().has_value());
    EXPECT_EQ(*t.genus(), *e.genus);
    EXPECT_TRUE(t.watertight());
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(std::string(t.inward() ? "inward" : "outward"), e.orientation);
  } else {
    EXPECT_FALSE(t.closed());
    EXPECT_GT(t.signed_volume, 0.0);  // open, but its faces point outward
  }
  EXPECT_EQ(rep.has_normals, e.normals);
  EXPECT_FALSE(rep.has_uvs);
}

TEST_P(SharedMesh, FlipInwardMakesEveryClosedMeshOutward) {
  LUCENT_NEED_DATA(data);
  const Expected& e = GetParam();
  Result<ImportedMesh> r = import_mesh(data / "meshes" / e.file, {.flip_inward = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(signed_volume(r->mesh), 0.0);
  // Open meshes are never flipped: "inward" is not defined without a closed surface.
  EXPECT_EQ(r->report.flipped, e.genus.has_value() && std::string(e.orientation) == "inward");
  ASSERT_EQ(r->mesh.normals.size(), r->mesh.positions.size());
}

std::string name_of(const ::testing::TestParamInfo<Expected>& info) {
  std::string n = info.param.file;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Stanford, SharedMesh, ::testing::ValuesIn(kMeshes), name_of);

TEST(SharedData, TheBuddhaLosesItsSliversWhenCleaned) {
  // happy_buddha_54k joins its 32 duplicate positions with 62 zero-area triangles; cleaning drops
  // them (and says so), and the report shows what that does to the surface.
  LUCENT_NEED_DATA(data);
  const std::filesystem::path file = data / "meshes/buddha/happy_buddha_54k.obj";
  Result<ImportedMesh> r = import_mesh(file, {.analyze_file_topology = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->report.degenerate_dropped, 62u);
  EXPECT_EQ(r->mesh.triangle_count(), 54384u - 62u);
  const MeshReport rep = make_mesh_report(file.string(), *r);
  EXPECT_NE(format_text(rep).find("dropped 62 degenerate triangles"), std::string::npos);
}

}  // namespace
}  // namespace lucent
