// Tables 1-4 against hand-computed answers, the statistics against known values, and the formats.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/plots.h"
#include "analysis/report.h"
#include "analysis/stats.h"
#include "experiment/responses_csv.h"
#include "experiment/session.h"
#include "test_support.h"

namespace lucent::analysis {
namespace {

using test::TempDir;

// 2 geometries x 2 textures x 2 lightings x 1 area (fixed) + diffused dynamic; 2 repetitions.
const char* kProtocol = R"(
[study]
name = "known"
[scale]
values = [0, 1, 2, 3, 4, 5, 6]
[stimuli]
geometries = ["bunny", "dragon"]
textures = ["none", "texture1"]
[factors]
lighting = ["diffused", "back"]
area = ["whole"]
view = ["fixed", "dynamic"]
[[parts]]
view = "fixed"
lighting = ["diffused", "back"]
area = ["whole"]
[[parts]]
view = "dynamic"
lighting = ["diffused"]
area = ["whole"]
[design]
repetitions = 2
)";

// Ratings chosen so that every number below can be checked by hand.
//   participant a: bunny/none/diffused 2 and 4 (mean 3), bunny/texture1/diffused 5 and 5
//   participant b: bunny/none/diffused 1 and 1,           bunny/texture1/diffused 4 and 2 (mean 3)
// Table 1 bunny/none diffused = (3 + 1) / 2 = 2; bunny/texture1 diffused = (5 + 3) / 2 = 4 (marked).
std::string known_csv() {
  std::string s = "participant,geometry,texture,lighting,area,view,rating\n";
  auto row = [&](const char* p, const char* g, const char* x, const char* l, const char* v, int r) {
    s += std::string(p) + "," + g + "," + x + "," + l + ",whole," + v + "," + std::to_string(r) + "\n";
  };
  row("a", "bunny", "none", "diffused", "fixed", 2);
  row("a", "bunny", "none", "diffused", "fixed", 4);
  row("a", "bunny", "texture1", "diffused", "fixed", 5);
  row("a", "bunny", "texture1", "diffused", "fixed", 5);
  row("a", "bunny", "none", "back", "fixed", 6);
  row("a", "bunny", "texture1", "back", "fixed", 2);
  row("a", "bunny", "none", "diffused", "dynamic", 1);
  row("a", "bunny", "texture1", "diffused", "dynamic", 3);
  row("b", "bunny", "none", "diffused", "fixed", 1);
  row("b", "bunny", "none", "diffused", "fixed", 1);
  row("b", "bunny", "texture1", "diffused", "fixed", 4);
  row("b", "bunny", "texture1", "diffused", "fixed", 2);
  row("b", "bunny", "none", "back", "fixed", 4);
  row("b", "bunny", "texture1", "back", "fixed", 4);
  row("b", "bunny", "none", "diffused", "dynamic", 3);
  row("b", "bunny", "texture1", "diffused", "dynamic", 5);
  row("b", "dragon", "none", "diffused", "fixed", 3);  // dragon: one participant, one cell
  return s;
}

Analysis make(const TempDir& dir, bool complete_only = false) {
  test::write_file(dir / "p.toml", kProtocol);
  test::write_file(dir / "r.csv", known_csv());
  auto p = experiment::load_protocol(dir / "p.toml");
  EXPECT_TRUE(p.ok()) << p.error().message;
  auto rows = experiment::read_responses(*p, dir / "r.csv");
  EXPECT_TRUE(rows.ok()) << rows.error().message;
  auto st = experiment::Store::open(dir / "s.db");
  EXPECT_TRUE(st.ok());
  EXPECT_TRUE((*st)->import_rows(*p, *rows, "r.csv").ok());
  // And an unfinished session of a third participant.
  auto rec = (*st)->open_session(*p, "c", "headless", false);
  EXPECT_TRUE(rec.ok());
  EXPECT_TRUE((*st)->record(experiment::rating_response(rec->id, 0, 6, -1)).ok());
  AnalysisOptions opts;
  opts.complete_only = complete_only;
  Result<Analysis> a = analyze(dir / "s.db", opts);
  EXPECT_TRUE(a.ok()) << a.error().message;
  return std::move(a).value();
}

TEST(Tables, KnownAnswers) {
  TempDir dir;
  const Analysis a = make(dir, true);  // finished sessions only: a and b
  EXPECT_EQ(a.participants, 2u);
  const Table& t1 = a.table1;
  ASSERT_EQ(t1.rows.size(), 4u);     // bunny/none, bunny/texture1, dragon/none, dragon/texture1
  ASSERT_EQ(t1.columns.size(), 2u);  // diffused/whole, back/whole
  EXPECT_DOUBLE_EQ(*t1.cells[0][0].value, 2.0);
  EXPECT_DOUBLE_EQ(*t1.cells[1][0].value, 4.0);
  EXPECT_TRUE(t1.cells[1][0].marked);
  EXPECT_FALSE(t1.cells[0][0].marked);               // the no-texture row is never marked
  EXPECT_DOUBLE_EQ(*t1.cells[0][1].value, 5.0);      // back: (6 + 4) / 2
  EXPECT_DOUBLE_EQ(*t1.cells[1][1].value, 3.0);      // (2 + 4) / 2, lower: not marked
  EXPECT_FALSE(t1.cells[1][1].marked);
  EXPECT_DOUBLE_EQ(*t1.cells[2][0].value, 3.0);      // dragon / none: one participant
  EXPECT_FALSE(t1.cells[3][0].value.has_value());    // no data
  EXPECT_EQ(t1.decimals, 1);                         // every value has one decimal at most
  // n, SD and the t interval of bunny/texture1/diffused: participants' means 5 and 3.
  const Describe& d = t1.cells[1][0].stats;
  EXPECT_EQ(d.n, 2u);
  EXPECT_NEAR(d.sd, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(d.ci_hi - d.mean, 12.7062047 * std::sqrt(2.0) / std::sqrt(2.0), 1e-5);

  // Table 2: bunny whole = mean of its Table 1 cells (2 + 4 + 5 + 3) / 4 = 3.5; only one area.
  EXPECT_DOUBLE_EQ(*a.table2.cells[0][0].value, 3.5);
  // Table 3: bunny diffused (2 + 4) / 2 = 3, back (5 + 3) / 2 = 4: back marked.
  EXPECT_DOUBLE_EQ(*a.table3.cells[0][0].value, 3.0);
  EXPECT_DOUBLE_EQ(*a.table3.cells[0][1].value, 4.0);
  EXPECT_TRUE(a.table3.cells[0][1].marked);
  EXPECT_FALSE(a.table3.cells[0][0].marked);
  // Table 4 (diffused): fixed (2 + 4) / 2 = 3; dynamic none (1 + 3) / 2 = 2, texture1 (3 + 5) / 2 = 4 -> 3.
  EXPECT_DOUBLE_EQ(*a.table4.cells[0][0].value, 3.0);
  EXPECT_DOUBLE_EQ(*a.table4.cells[0][1].value, 3.0);
  EXPECT_TRUE(a.table4.cells[0][0].marked && a.table4.cells[0][1].marked);  // a tie marks both
}

TEST(Tables, IncompleteDataIsListed) {
  TempDir dir;
  const Analysis all = make(dir, false);
  EXPECT_EQ(all.participants, 3u);
  ASSERT_EQ(all.unfinished_participants.size(), 1u);
  EXPECT_NE(all.unfinished_participants[0].find("c (session 1: running, 1 of"), std::string::npos)
      << all.unfinished_participants[0];
  bool dragon_listed = false;
  for (const std::string& s : all.incomplete_cells)
    dragon_listed |= s.find("dragon / none / diffused / whole / fixed: 1 of") != std::string::npos;
  EXPECT_TRUE(dragon_listed);
  const std::string md = tables_markdown(all);
  EXPECT_NE(md.find("unfinished: c"), std::string::npos);
}

TEST(Tables, FormatsMarkTheirOwnWay) {
  TempDir dir;
  const Analysis a = make(dir, true);
  const std::string md = tables_markdown(a), tex = tables_latex(a), csv = tables_csv(a.table1);
  EXPECT_NE(md.find("| bunny / texture1 | **4.0** | 3.0 |"), std::string::npos) << md;
  EXPECT_NE(tex.find("bunny / texture1 & \\textcolor{red}{4.0} & 3.0"), std::string::npos) << tex;
  EXPECT_NE(csv.find("bunny / texture1,diffused / whole,4,1,2,1.4142135623730951,"), std::string::npos) << csv;
  const std::string html = report_html(a, {"<?xml version='1.0'?><svg id='plot'></svg>"});
  EXPECT_NE(html.find("<td class=\"m\" title=\"n 2, SD 1.41"), std::string::npos);
  EXPECT_NE(html.find("<svg id='plot'>"), std::string::npos);  // inline: the file stands alone
  EXPECT_EQ(html.find("<?xml"), std::string::npos);

  Result<std::vector<std::filesystem::path>> files = write_report(a, {"all"}, dir / "out", dir / "s.db");
  ASSERT_TRUE(files.ok()) << files.error().message;
  for (const char* f : {"table1.csv", "table4.csv", "tests.csv", "tables.md", "tables.tex", "report.html",
                        "boxplot_bunny.png", "boxplot_bunny.svg", "psych-ds/dataset_description.json",
                        "psych-ds/data/study-known_data.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  EXPECT_GT(std::filesystem::file_size(dir / "out/boxplot_bunny.png"), 1000u);
  EXPECT_NE(test::read_file(dir / "out/psych-ds/dataset_description.json").find("\"@type\": \"Dataset\""), std::string::npos);
  const std::string data = test::read_file(dir / "out/psych-ds/data/study-known_data.csv");
  // The header, the 17 imported rows and participant c's one answer: sharing keeps unfinished data.
  EXPECT_EQ(std::count(data.begin(), data.end(), '\n'), 1 + 17 + 1);
}

TEST(Stats, KnownValues) {
  EXPECT_NEAR(t_quantile(0.975, 9), 2.2621572, 1e-6);
  EXPECT_NEAR(t_quantile(0.975, 1), 12.7062047, 1e-5);
  EXPECT_NEAR(t_cdf(0.0, 5), 0.5, 1e-12);
  EXPECT_NEAR(incomplete_beta(2, 3, 0.4), 0.5248, 1e-12);  // I_0.4(2, 3) = 0.5248 exactly
  // Exact: six positive differences without ties: p = 2 / 2^6.
  Wilcoxon w = wilcoxon_signed_rank({1, 2, 3, 4, 5, 6}, {0, 0, 0, 0, 0, 0});
  EXPECT_TRUE(w.exact);
  EXPECT_DOUBLE_EQ(w.w_plus, 21);
  EXPECT_NEAR(w.p, 2.0 / 64.0, 1e-15);
  EXPECT_DOUBLE_EQ(w.rank_biserial, 1.0);
  // Ties: four differences of 1 (ranks 2.5): W+ 10, mean 5, var 7.5 - 60 / 48 = 6.25,
  // z = (10 - 5 - 0.5) / 2.5 = 1.8, p = 2 (1 - Phi(1.8)) = 0.0718607.
  w = wilcoxon_signed_rank({2, 2, 2, 2, 5}, {1, 1, 1, 1, 5});  // the zero difference is dropped
  EXPECT_FALSE(w.exact);
  EXPECT_EQ(w.n, 4u);
  EXPECT_NEAR(w.z, 1.8, 1e-12);
  EXPECT_NEAR(w.p, 0.0718607, 1e-6);
  EXPECT_NEAR(w.r, 0.9, 1e-12);
  EXPECT_EQ(wilcoxon_signed_rank({1, 1}, {1, 1}).p, 1.0);
  const std::vector<double> adj = holm({0.01, 0.04, 0.03, 0.005});
  EXPECT_NEAR(adj[0], 0.03, 1e-15);
  EXPECT_NEAR(adj[1], 0.06, 1e-15);
  EXPECT_NEAR(adj[2], 0.06, 1e-15);
  EXPECT_NEAR(adj[3], 0.02, 1e-15);
  const BoxStats b = box_stats({1, 2, 3, 4, 100});
  EXPECT_DOUBLE_EQ(b.median, 3);
  EXPECT_DOUBLE_EQ(b.q1, 2);
  EXPECT_DOUBLE_EQ(b.q3, 4);
  EXPECT_DOUBLE_EQ(b.max, 4);
  ASSERT_EQ(b.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(b.outliers[0], 100);
  const Describe d = describe({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(d.mean, 5);
  EXPECT_NEAR(d.sd, std::sqrt(32.0 / 7.0), 1e-12);
}

TEST(Tables, RefusesWhatIsNotASessionDatabase) {
  TempDir dir;
  EXPECT_FALSE(analyze(dir / "none.db").ok());
  test::write_file(dir / "junk.db", "not sqlite at all, just text that is long enough to be a header....");
  Result<Analysis> a = analyze(dir / "junk.db");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("junk.db"), std::string::npos);
}

}  // namespace
}  // namespace lucent::analysis
