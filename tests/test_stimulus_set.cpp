// Stimulus sets end to end through the command line: a build, a second build that does nothing,
// a changed grid that re-runs textures and what follows but not the bake, a broken geometry that
// does not stop the others, and set-file mistakes named by file, line and key.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;

test::ProcessRun lucent(const std::string& args) { return test::run_lucent(args); }
bool has(const test::ProcessRun& r, const std::string& s) { return r.output.find(s) != std::string::npos; }

std::string small_set(const std::string& gammas, bool broken) {
  std::string s = R"([set]
name = "tiny"
[bake]
resolution = 128
samples = 16
[textures]
thresholds = [64, 192]
gammas = )" + gammas + R"(
size = 128
spp = 8
make = ["none", "texture1"]
[export]
formats = ["3mf"]
[renders]
lighting = ["diffused", "back"]
areas = ["whole", "local"]
width = 96
height = 72
[[geometry]]
name = "scene"
size_mm = 60
local = { margin = 0.5, target = [0.5, 0.8, 0.5] }
)";
  if (broken) s += "[[geometry]]\nname = \"broken\"\nmesh = \"broken.obj\"\n";
  return s;
}

TEST(StimulusSet, BuildsOnceRebuildsOnlyWhatChangedAndIsolatesFailures) {
  TempDir dir;
  // The paper's filter bank (centres up to 180 cycles per image) needs a selection render of 360
  // pixels or more: a 128-pixel one is refused with the reason.
  test::write_file(dir / "tiny.toml", small_set("[1.0, 2.0]", true));
  test::write_file(dir / "broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  test::ProcessRun r = lucent("stimuli build '" + (dir / "tiny.toml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "tiny.toml:9: textures.size")) << r.output;
  EXPECT_TRUE(has(r, "Nyquist")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "build"));  // refused before anything was built
  // With a render large enough for the bank.
  std::string set = small_set("[1.0, 2.0]", true);
  set.replace(set.find("size = 128"), 10, "size = 384");
  test::write_file(dir / "tiny.toml", set);
  r = lucent("stimuli build '" + (dir / "tiny.toml").string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;  // the broken geometry's bad input
  EXPECT_TRUE(has(r, "4 stage(s) built")) << r.output;
  EXPECT_TRUE(has(r, "failed: broken: input") || has(r, "failed: broken: bake")) << r.output;
  EXPECT_TRUE(has(r, "broken.obj")) << r.output;
  const std::filesystem::path out = dir / "build" / "tiny";
  for (const char* f : {"manifest.json", "overview.png", "index.html", "scene/bake/ao.png", "scene/textures/texture1.png",
                        "scene/export/scene_texture1/scene_texture1.3mf", "scene/export/scene_none/scene_none.3mf",
                        "scene/renders/texture1_back_local.png", "scene/renders/none_diffused_whole.png"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  // The local area marked on the whole renders: the target (0.5, 0.8, 0.5) of the box is above
  // the middle (v < 0.5, from the top); the ring's radius is the local view's share of the whole
  // view's height, 0.5 x margin 0.5 / 1.1.
  const auto mark = nlohmann::json::parse(test::read_file(out / "scene/renders/local_mark.json"));
  EXPECT_NEAR(mark["radius"].get<double>(), 0.5 * 0.5 / 1.1, 1e-6);
  EXPECT_GT(mark["u"].get<double>(), 0.3);
  EXPECT_LT(mark["u"].get<double>(), 0.7);
  EXPECT_LT(mark["v"].get<double>(), 0.45);
  EXPECT_GT(mark["v"].get<double>(), 0.0);
  const auto m = nlohmann::json::parse(test::read_file(out / "manifest.json"));
  ASSERT_EQ(m["geometries"].size(), 2u);
  EXPECT_EQ(m["geometries"][0]["stages"]["bake"]["status"], "built");
  EXPECT_TRUE(m["geometries"][0]["stages"]["textures"]["outputs"].contains("texture1.png"));
  // The manifest's file hashes are what `sha256sum` prints for the files.
  EXPECT_EQ(m["manifest_version"], 2);
  const std::string listed = m["geometries"][0]["stages"]["textures"]["outputs"]["texture1.png"];
  const test::ProcessRun sum = test::run_command("sha256sum '" + (out / "scene/textures/texture1.png").string() + "'");
  ASSERT_EQ(sum.code, 0) << sum.output;
  EXPECT_EQ(sum.output.substr(0, 64), listed);
  EXPECT_TRUE(m["geometries"][1].contains("error"));
  EXPECT_GT(m["cpu_utilisation"].get<double>(), 0.0);

  // Nothing changed: nothing is built.
  r = lucent("stimuli build '" + (dir / "tiny.toml").string() + "'");
  EXPECT_TRUE(has(r, "0 stage(s) built, 4 up to date")) << r.output;
  // The grid changes: status names textures and what follows, not the bake.
  set.replace(set.find("[1.0, 2.0]"), 10, "[1.0, 3.0]");
  test::write_file(dir / "tiny.toml", set);
  r = lucent("stimuli status '" + (dir / "tiny.toml").string() + "'");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(has(r, "scene        bake     up to date")) << r.output;
  EXPECT_TRUE(has(r, "scene        textures stale: inputs or parameters changed")) << r.output;
  EXPECT_TRUE(has(r, "scene        renders  stale: an earlier stage changed")) << r.output;
  r = lucent("stimuli build '" + (dir / "tiny.toml").string() + "'");
  EXPECT_TRUE(has(r, "bake     up to date")) << r.output;
  EXPECT_TRUE(has(r, "3 stage(s) built, 1 up to date")) << r.output;
  // No partial folders are left anywhere.
  for (const auto& e : std::filesystem::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  // Turning the bake's denoiser on (a set bakes without it by default) makes the bake stale, and what follows.
  set.replace(set.find("samples = 16"), 12, "samples = 16\ndenoise = 0.7");
  test::write_file(dir / "tiny.toml", set);
  r = lucent("stimuli status '" + (dir / "tiny.toml").string() + "'");
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(has(r, "scene        bake     stale: inputs or parameters changed")) << r.output;
  EXPECT_TRUE(has(r, "scene        textures stale: an earlier stage changed")) << r.output;
}

TEST(StimulusSet, MistakesInTheSetFileNameFileLineAndKey) {
  TempDir dir;
  test::write_file(dir / "bad.toml", "[set]\nname = \"x\"\n[bake]\nresolutoin = 512\n[[geometry]]\nname = \"a\"\n");
  test::ProcessRun r = lucent("stimuli build '" + (dir / "bad.toml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "bad.toml:4")) << r.output;
  EXPECT_TRUE(has(r, "resolutoin")) << r.output;
  test::write_file(dir / "bad2.toml", "[renders]\nlighting = [\"diffused\", \"sideways\"]\n[[geometry]]\nname = \"a\"\n");
  r = lucent("stimuli status '" + (dir / "bad2.toml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "'sideways' is not one of")) << r.output;
  test::write_file(dir / "bad3.toml", "[set]\nname = \"x\"\n");
  r = lucent("stimuli build '" + (dir / "bad3.toml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r, "no [[geometry]]")) << r.output;
  EXPECT_EQ(lucent("stimuli frobnicate x.toml").code, 2);
}

TEST(StimulusSet, TheShippedSetsLoadAndTheStudyFindsItsScans) {
  LUCENT_NEED_DATA(data);
  test::ProcessRun r = lucent("stimuli status '" + std::string(LUCENT_SOURCE_DIR) + "/stimuli/printed-texture-study.toml' --mesh-root '" +
                              (data / "meshes").string() + "' --env-root '" + (data / "env").string() + "' --out '" +
                              (std::filesystem::temp_directory_path() / "lucent-no-such-build").string() + "'");
  EXPECT_EQ(r.code, 0) << r.output;
  for (const char* g : {"dragon", "bunny", "buddha", "armadillo"}) EXPECT_TRUE(has(r, std::string(g) + " ")) << g;
  EXPECT_FALSE(has(r, "cannot be read")) << r.output;
  EXPECT_TRUE(has(r, "16 stage(s) to build")) << r.output;
  r = lucent("stimuli status '" + std::string(LUCENT_SOURCE_DIR) + "/stimuli/default.toml' --out '" +
             (std::filesystem::temp_directory_path() / "lucent-no-such-build").string() + "'");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "4 stage(s) to build")) << r.output;
}

}  // namespace
}  // namespace lucent
