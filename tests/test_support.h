// Shared test helpers: the shared data folder, temporary folders, small mesh builders.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstdint>
#include <cmath>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>

#include "core/default_scene.h"
#include "core/mesh.h"

namespace lucent::test {

// ../shared/data beside the project (LUCENT_DATA_DIR at configure time, or the environment
// variable of the same name). Absent in a user's clone: tests that need it skip, except under
// LUCENT_REQUIRE_DATA=1 (CI), where its absence fails them.
inline std::optional<std::filesystem::path> data_dir() {
  const char* env = std::getenv("LUCENT_DATA_DIR");
  std::filesystem::path p = env && *env ? std::filesystem::path(env) : std::filesystem::path(LUCENT_TEST_DATA_DIR);
  if (std::filesystem::is_directory(p / "meshes")) return p;
  return std::nullopt;
}

inline bool data_required() {
  const char* env = std::getenv("LUCENT_REQUIRE_DATA");
  return env && std::string(env) == "1";
}

#define LUCENT_NEED_DATA(var)                                                                         \
  const auto var##_opt = ::lucent::test::data_dir();                                                 \
  if (!var##_opt) {                                                                                   \
    if (::lucent::test::data_required()) FAIL() << "shared test data not found at " LUCENT_TEST_DATA_DIR \
                                                   " (LUCENT_REQUIRE_DATA=1 makes this a failure)";   \
    GTEST_SKIP() << "shared test data (../shared/data) is absent: skipped";                          \
  }                                                                                                   \
  const std::filesystem::path var = *var##_opt

// A directional lamp of irradiance pi (radiance scale 1) reflected off a rough dielectric of index
// `ior` (outside 1) with GGX roughness alpha towards wo, normal n, lamp direction l (unit): the
// microfacet BRDF (Walter et al. 2007) times pi n.l, written out here from the papers' formulas in
// double precision: the exact unpolarised Fresnel, Trowbridge-Reitz D, Smith's height-correlated
// G2 (Heitz 2014). The path tracer's boundary and the translucent shader are tested against it.
inline double microfacet_lamp_reflection(const glm::dvec3& n, const glm::dvec3& l, const glm::dvec3& wo, double ior,
                                         double alpha) {
  const double pi = 3.14159265358979323846;
  auto fresnel = [&](double c) {
    const double s2 = 1.0 - c * c, st2 = s2 / (ior * ior);
    if (st2 >= 1.0) return 1.0;
    const double ct = std::sqrt(1.0 - st2);
    const double rs = (c - ior * ct) / (c + ior * ct), rp = (ior * c - ct) / (ior * c + ct);
    return 0.5 * (rs * rs + rp * rp);
  };
  auto D = [&](double cm) {
    const double a2 = alpha * alpha, c2 = cm * cm, t = c2 * (a2 - 1.0) + 1.0;
    return a2 / (pi * t * t);
  };
  auto Lambda = [&](double c) {
    const double tan2 = (1.0 - c * c) / (c * c);
    return 0.5 * (-1.0 + std::sqrt(1.0 + alpha * alpha * tan2));
  };
  const double co = glm::dot(n, wo), cl = glm::dot(n, l);
  if (co <= 0.0 || cl <= 0.0) return 0.0;
  const glm::dvec3 h = glm::normalize(wo + l);
  return pi * fresnel(glm::dot(wo, h)) * D(glm::dot(n, h)) / (1.0 + Lambda(co) + Lambda(cl)) / (4.0 * co);
}

// An icosphere of radius r, outward, with exact normals.
inline Mesh icosphere(float r, int level) { return make_icosphere(r, level); }

// An axis-aligned box, outward, flat normals (four vertices per face).
inline Mesh box(const glm::vec3& lo, const glm::vec3& hi) {
  Mesh m;
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, glm::vec3 n) {
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {a, b, c, d});
    m.normals.insert(m.normals.end(), {n, n, n, n});
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  };
  const glm::vec3 l = lo, h = hi;
  quad({l.x, l.y, h.z}, {h.x, l.y, h.z}, {h.x, h.y, h.z}, {l.x, h.y, h.z}, {0, 0, 1});
  quad({h.x, l.y, l.z}, {l.x, l.y, l.z}, {l.x, h.y, l.z}, {h.x, h.y, l.z}, {0, 0, -1});
  quad({h.x, l.y, h.z}, {h.x, l.y, l.z}, {h.x, h.y, l.z}, {h.x, h.y, h.z}, {1, 0, 0});
  quad({l.x, l.y, l.z}, {l.x, l.y, h.z}, {l.x, h.y, h.z}, {l.x, h.y, l.z}, {-1, 0, 0});
  quad({l.x, h.y, h.z}, {h.x, h.y, h.z}, {h.x, h.y, l.z}, {l.x, h.y, l.z}, {0, 1, 0});
  quad({l.x, l.y, l.z}, {h.x, l.y, l.z}, {h.x, l.y, h.z}, {l.x, l.y, h.z}, {0, -1, 0});
  m.submeshes = {{"box", 0, uint32_t(m.indices.size())}};
  return m;
}

// A fresh, empty folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("lucent-") + (info ? info->test_suite_name() + std::string("-") + info->name() : "t");
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::filesystem::path& p, const std::string& content) {
  std::ofstream out(p, std::ios::binary);
  out << content;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A shell command's outcome: exit code (-1 when it did not exit), whether SIGKILL ended it,
// and its stdout and stderr together.
struct ProcessRun {
  int code = -1;
  bool killed = false;
  std::string output;
};

inline ProcessRun run_command(const std::string& command) {
  ProcessRun r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  // popen runs through sh: a child killed by a signal shows as exit 128 + signal.
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.killed = r.code == 128 + 9 || (WIFSIGNALED(status) && WTERMSIG(status) == 9);
  return r;
}

// A unit cube [0,1]^3, 8 vertices, 12 triangles, outward.
#ifdef LUCENT_BINARY
// The built `lucent` with these arguments (quoted by the caller where they hold paths).
inline ProcessRun run_lucent(const std::string& args) {
  return run_command(std::string("'") + LUCENT_BINARY + "' " + args);
}
#endif
inline bool output_has(const ProcessRun& r, const std::string& s) { return r.output.find(s) != std::string::npos; }

// The texels (y * res + x, rows from the image's top) that a mesh's UV triangles reach, found
// independently of the baker's rasteriser: a texel counts when any of n x n points spread inside
// it lies in a triangle, edges included (n = 1: its centre alone).
inline std::vector<uint32_t> uv_texels(const Mesh& mesh, int res, int n) {
  std::vector<uint8_t> hit(size_t(res) * size_t(res), 0);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    glm::dvec2 v[3];
    for (int k = 0; k < 3; ++k) {
      const glm::vec2 uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
      v[k] = {uv.x * res, (1.0 - uv.y) * res};
    }
    const double area = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if (area == 0) continue;
    const int x0 = std::max(0, int(std::floor(std::min({v[0].x, v[1].x, v[2].x})))),
              x1 = std::min(res - 1, int(std::floor(std::max({v[0].x, v[1].x, v[2].x}))));
    const int y0 = std::max(0, int(std::floor(std::min({v[0].y, v[1].y, v[2].y})))),
              y1 = std::min(res - 1, int(std::floor(std::max({v[0].y, v[1].y, v[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int s = 0; s < n * n && !hit[size_t(y) * size_t(res) + size_t(x)]; ++s) {
          const glm::dvec2 q(x + (s % n + 0.5) / n, y + (s / n + 0.5) / n);
          bool in = true;
          for (int e = 0; e < 3; ++e) {
            const glm::dvec2 a = v[e], b = v[(e + 1) % 3];
            in = in && ((b.x - a.x) * (q.y - a.y) - (q.x - a.x) * (b.y - a.y)) * area >= 0;
          }
          if (in) hit[size_t(y) * size_t(res) + size_t(x)] = 1;
        }
  }
  std::vector<uint32_t> out;
  for (size_t i = 0; i < hit.size(); ++i)
    if (hit[i]) out.push_back(uint32_t(i));
  return out;
}

inline Mesh make_cube() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.indices = {0, 2, 1, 0, 3, 2,  4, 5, 6, 4, 6, 7,  0, 1, 5, 0, 5, 4,
               3, 7, 6, 3, 6, 2,  0, 4, 7, 0, 7, 3,  1, 2, 6, 1, 6, 5};
  return m;
}

// A stimulus set small enough for seconds: the default scene, a 2 x 2 grid, one print format and
// one render (the app's end-to-end test and the study library's test build it).
inline constexpr const char* kTinySet = R"([set]
name = "tiny"
[bake]
resolution = 128
samples = 8
[textures]
thresholds = [64, 192]
gammas = [1.0, 2.0]
size = 384
spp = 4
make = ["none", "texture1"]
[export]
formats = ["glb"]
[renders]
lighting = ["diffused"]
areas = ["whole"]
width = 96
height = 72
[[geometry]]
name = "scene"
size_mm = 60
)";

}  // namespace lucent::test
