// Memory bounds: each job's estimate (import, bake, export) is an upper bound of the peak it
// really takes, measured on the running `lucent`, and a job whose estimate exceeds what it may
// use is refused before it starts, with the estimate and the bound in its message.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>

#include "bake/baker.h"
#include "core/memory.h"
#include "io/mesh_import.h"
#include "print/package.h"
#include "test_support.h"

extern char** environ;

namespace lucent {
namespace {

using test::TempDir;

// `lucent` with these arguments, its exit code and peak resident size (bytes), output discarded.
struct Measured {
  int code = -1;
  uint64_t peak_bytes = 0;
};
Measured run_measured(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s{LUCENT_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  Measured m;
  if (posix_spawn(&pid, LUCENT_BINARY, &fa, nullptr, argv.data(), environ) != 0) return m;
  posix_spawn_file_actions_destroy(&fa);
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid) return m;
  m.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  m.peak_bytes = uint64_t(ru.ru_maxrss) * 1024;  // Linux reports KiB
  return m;
}

// A binary little-endian PLY of `mesh` (positions and triangles).
void write_ply(const std::filesystem::path& p, const Mesh& mesh) {
  std::ofstream out(p, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << mesh.positions.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << mesh.triangle_count()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const glm::vec3& v : mesh.positions) out.write(reinterpret_cast<const char*>(&v), 12);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const char n = 3;
    out.write(&n, 1);
    out.write(reinterpret_cast<const char*>(&mesh.indices[3 * t]), 12);
  }
}

TEST(Memory, EachJobsEstimateBoundsItsMeasuredPeak) {
  // 327,680 triangles (an icosphere, level 7): import (lucent info, which also analyses the
  // topology), a bake at 1024^2 and an export in all four formats. Each peak must lie under its
  // estimate, and above a third of it (a bound that loose would refuse jobs that fit).
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under AddressSanitizer the shadow memory and quarantine inflate every peak";
#endif
  TempDir dir;
  const Mesh sphere = test::icosphere(1.0f, 7);
  const uint64_t triangles = sphere.triangle_count();
  ASSERT_EQ(triangles, 327680u);
  write_ply(dir / "sphere.ply", sphere);
  struct Job {
    const char* name;
    std::vector<std::string> args;
    uint64_t estimate;
  };
  const std::string bake = (dir / "bake").string();
  const std::vector<Job> jobs = {
      {"import", {"info", (dir / "sphere.ply").string()}, import_memory_estimate(triangles)},
      {"bake", {"bake", (dir / "sphere.ply").string(), "--out", bake, "--res", "1024", "--samples", "1"},
       std::max(import_memory_estimate(triangles), bake::bake_memory_estimate(triangles, 1024, false))},
      {"export", {"export", bake, "--texture", bake + "/ao.png", "--out", (dir / "print").string(), "--format", "all", "--force"},
       0},
  };
  for (const Job& job : jobs) {
    SCOPED_TRACE(job.name);
    const Measured m = run_measured(job.args);
    ASSERT_EQ(m.code, 0);
    uint64_t estimate = job.estimate;
    if (estimate == 0) {  // the export reads the bake's mesh.glb, then packages it
      std::error_code ec;
      const uint64_t glb = std::filesystem::file_size(dir / "bake" / "mesh.glb", ec);
      estimate = std::max(gltf_memory_estimate(glb), print::package_memory_estimate(triangles, 4));
    }
    std::printf("%s: peak %s, estimate %s\n", job.name, format_bytes(m.peak_bytes).c_str(), format_bytes(estimate).c_str());
    EXPECT_LE(m.peak_bytes, estimate);
    EXPECT_GE(m.peak_bytes, estimate / 3);
  }
}

TEST(Memory, AJobOverItsBoundIsRefusedBeforeItStarts) {
  // LUCENT_MAX_MEMORY below each job's estimate: refused with exit 1, the estimate and the bound
  // named, and no output written.
  TempDir dir;
  const std::string lucent = std::string("'") + LUCENT_BINARY + "' ";
  // A bake of the default scene at 4096^2 needs more than 256 MiB (its texels alone take 32 B each).
  ASSERT_GT(bake::bake_memory_estimate(81920, 4096, false), 256ull << 20);
  test::ProcessRun r = test::run_command("LUCENT_MAX_MEMORY=256M " + lucent + "bake --out '" + (dir / "b").string() + "' --res 4096");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(test::output_has(r, "baking 81920 triangles into 4096^2 texels needs about")) << r.output;
  EXPECT_TRUE(test::output_has(r, "256 MiB may be used")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "b"));
  // An import over its bound, named by the file, before Assimp reads it.
  write_ply(dir / "sphere.ply", test::icosphere(1.0f, 5));
  ASSERT_GT(import_memory_estimate(20480), 100ull << 20);
  r = test::run_command("LUCENT_MAX_MEMORY=100M " + lucent + "info '" + (dir / "sphere.ply").string() + "'");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(test::output_has(r, "sphere.ply: importing 20480 triangles needs about")) << r.output;
  // An export over its bound (the import of the bake's GLB fits under it): no package folder.
  ASSERT_EQ(test::run_command(lucent + "bake --out '" + (dir / "b").string() + "' --res 128 --samples 1").code, 0);
  const uint64_t glb = std::filesystem::file_size(dir / "b" / "mesh.glb");
  const uint64_t export_need = print::package_memory_estimate(81920, 4);
  ASSERT_LT(gltf_memory_estimate(glb), export_need);
  const uint64_t bound = (gltf_memory_estimate(glb) + export_need) / 2;
  r = test::run_command("LUCENT_MAX_MEMORY=" + std::to_string(bound) + " " + lucent + "export '" + (dir / "b").string() +
                        "' --texture '" + (dir / "b/ao.png").string() + "' --out '" + (dir / "p").string() + "' --format all --force");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(test::output_has(r, "exporting 81920 triangles needs about")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "p"));
}

}  // namespace
}  // namespace lucent
