// The stimulus-set pipeline as a library (src/study): the stage runner's log and progress go to
// the caller's sinks, a second build finds every stage up to date, cancelling stops before the
// next stage, and set-file mistakes name the file, line and key.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

#include "study/stimulus_set.h"
#include "test_support.h"

namespace lucent::study {
namespace {


size_t count(const std::vector<std::string>& lines, const std::string& s) {
  size_t n = 0;
  for (const std::string& l : lines) n += l.find(s) != std::string::npos;
  return n;
}

TEST(Study, BuildsThroughTheCallersSinksAndRebuildsNothingTheSecondTime) {
  const test::TempDir dir;
  test::write_file(dir / "lib.toml", test::kTinySet);
  Result<SetSpec> set = load_set(dir / "lib.toml", std::nullopt);
  ASSERT_TRUE(set.ok()) << set.error().message;
  std::mutex m;
  std::vector<std::string> lines;
  double last_progress = -1;
  BuildControl c;
  c.log = [&](const std::string& l) {
    std::lock_guard<std::mutex> lock(m);
    lines.push_back(l);
  };
  c.progress = [&](const std::string&, double f) {
    std::lock_guard<std::mutex> lock(m);
    last_progress = f;
  };
  const BuildSummary first = build_set(*set, dir / "build", c);
  ASSERT_TRUE(first.failures.empty()) << first.failures.front();
  EXPECT_EQ(first.built, 4u);  // bake, textures, export, renders
  EXPECT_EQ(count(lines, "building"), 4u);
  EXPECT_EQ(count(lines, "built in"), 4u);
  EXPECT_GT(last_progress, 0.7);
  for (const GeometryStatus& g : set_status(*set, dir / "build"))
    for (const StageStatus& st : g.stages) EXPECT_TRUE(st.up_to_date) << st.stage << ": " << st.why;
  lines.clear();
  const BuildSummary second = build_set(*set, dir / "build", c);
  EXPECT_EQ(second.built, 0u);
  EXPECT_EQ(second.cached, 4u);
  EXPECT_EQ(count(lines, "up to date"), 4u);
  // Cancelled before it starts: every stage reports it and nothing is built.
  const std::atomic<bool> stop{true};
  BuildControl cancelled;
  cancelled.cancel = &stop;
  const BuildSummary none = build_set(*set, dir / "other", cancelled);
  EXPECT_EQ(none.built, 0u);
  ASSERT_FALSE(none.failures.empty());
  EXPECT_NE(none.failures.front().find("cancelled"), std::string::npos) << none.failures.front();
  EXPECT_NE(none.exit_code, 0);
}

TEST(Study, MistakesInTheSetFileNameFileLineAndKey) {
  const test::TempDir dir;
  test::write_file(dir / "bad.toml", "[set]\nname = \"x\"\n[bake]\nresolution = 3\n[[geometry]]\nname = \"g\"\n");
  Result<SetSpec> set = load_set(dir / "bad.toml", std::nullopt);
  ASSERT_FALSE(set.ok());
  EXPECT_NE(set.error().message.find("bad.toml:4"), std::string::npos) << set.error().message;
  EXPECT_NE(set.error().message.find("bake.resolution"), std::string::npos) << set.error().message;
}

}  // namespace
}  // namespace lucent::study
