// Experiments beyond one design: protocols with any factors (declared or from a conditions CSV),
// blocking and repetitions by any factor, the four response methods end to end (the runner, the
// store, the analysis), the participant form, the per-session files, the Latin-square rows and
// the display profile. Known answers throughout.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <cmath>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "analysis/report.h"
#include "analysis/stats.h"
#include "analysis/tables.h"
#include "experiment/responses_csv.h"
#include "experiment/session.h"
#include "experiment/session_files.h"
#include "test_support.h"

namespace lucent::experiment {
namespace {

using test::TempDir;
using test::write_file;

const std::filesystem::path kProtocols = std::filesystem::path(LUCENT_SOURCE_DIR) / "protocols";

Protocol parse(const std::string& text, const std::filesystem::path& base = {}) {
  Result<Protocol> p = parse_protocol(text, "p.toml", base);
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.ok() ? p.value() : Protocol{};
}

std::string refusal(const std::string& text, const std::filesystem::path& base = {}) {
  Result<Protocol> p = parse_protocol(text, "p.toml", base);
  EXPECT_FALSE(p.ok()) << "accepted:\n" << text;
  return p.ok() ? "" : p.error().message;
}

const char* kAnyFactors = R"(
[study]
name = "any"
[scale]
values = [1, 2, 3, 4, 5]
[factors]
speed = ["slow", "fast"]
[factors.medium]
levels = ["wax", "milk", "jade"]
[factors.size]
levels = ["small", "large"]
[[parts]]
size = "small"
[[parts]]
size = "large"
medium = ["wax", "jade"]
repetitions = 3
[design]
block_by = "medium"
)";

TEST(AnyDesign, FactorsOfAnyNameInTheOrderWrittenWithPartsBlocksAndRepetitions) {
  const Protocol p = parse(kAnyFactors);
  ASSERT_EQ(p.factors.size(), 3u);
  EXPECT_EQ(p.factors[0].name, "speed");  // the file's order, not toml++'s sorted one
  EXPECT_EQ(p.factors[1].name, "medium");
  EXPECT_EQ(p.factors[2].name, "size");
  EXPECT_EQ(p.factors[1].levels, (std::vector<std::string>{"wax", "milk", "jade"}));
  ASSERT_EQ(p.parts.size(), 2u);
  EXPECT_EQ(p.parts[0].conditions.size(), 6u);  // 2 speeds x 3 media, small
  EXPECT_EQ(p.parts[1].conditions.size(), 4u);  // 2 speeds x 2 media, large
  EXPECT_EQ(p.parts[1].repetitions, 3);
  EXPECT_EQ(p.trials_per_participant(), 6u + 4u * 3u);
  EXPECT_EQ(p.parts[0].conditions[0].describe(), "slow / wax / small");  // the last factor varies fastest
  EXPECT_EQ(p.parts[0].conditions[1].describe(), "slow / milk / small");
  EXPECT_EQ(p.latin_rows(), 6);  // 3 blocks (odd: 6 rows), then 2 (2 rows): lcm 6
  // Blocks by medium: each block holds one medium; the block orders follow the Latin square.
  for (int row = 0; row < 6; ++row) {
    const Schedule s = make_schedule(p, row, 42);
    ASSERT_EQ(s.trials.size(), 18u);
    std::vector<std::string> order;
    int last_block = -1;
    for (const Trial& t : s.trials) {
      if (t.block != last_block) order.push_back(t.condition.level("medium")), last_block = t.block;
      EXPECT_EQ(t.condition.level("medium"), order.back()) << "trial " << t.index;
    }
    ASSERT_EQ(order.size(), 5u);
    const auto sq3 = balanced_latin_square(3), sq2 = balanced_latin_square(2);
    const std::vector<std::string> media = {"wax", "milk", "jade"}, large = {"wax", "jade"};
    for (int k = 0; k < 3; ++k) EXPECT_EQ(order[size_t(k)], media[size_t(sq3[size_t(row) % 6][size_t(k)])]);
    for (int k = 0; k < 2; ++k) EXPECT_EQ(order[size_t(3 + k)], large[size_t(sq2[size_t(row) % 2][size_t(k)])]);
  }
  // The stored key keeps every factor and reads back to the same condition.
  const Condition& c = p.parts[1].conditions[3];
  EXPECT_EQ(c.key(), "speed=fast;medium=jade;size=large");
  EXPECT_EQ(Condition::from_key(c.key()), c);
}

TEST(AnyDesign, TheShippedStudyGivesTheScheduleOfTheFixedFactorDesign) {
  Result<Protocol> p = load_protocol(kProtocols / "printed-texture-study.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_TRUE(p->paper_design());
  EXPECT_EQ(p->block_by, "lighting");
  // The fixed-factor algorithm of schema 1-3, written out: per part, lighting blocks in the Latin
  // square row's order, within a block repetition x geometry x texture x area, Fisher-Yates from
  // the seed's one generator.
  for (uint64_t seed : {1ull, 99ull, 0x62ef40b68eacc93bull})
    for (int row = 0; row < 4; ++row) {
      std::vector<Condition> expect;
      SplitMix64 rng{seed};
      struct Part {
        std::string view;
        std::vector<std::string> lightings;
      };
      for (const Part& part : {Part{"fixed", {"diffused", "top", "front", "back"}}, Part{"dynamic", {"diffused"}}}) {
        const auto square = balanced_latin_square(int(part.lightings.size()));
        for (int li : square[size_t(row) % square.size()]) {
          std::vector<Condition> block;
          for (const std::string g : {"dragon", "bunny", "buddha", "armadillo"})
            for (const std::string t : {"none", "texture1", "texture2"})
              for (const std::string a : {"whole", "local"}) block.push_back({g, t, part.lightings[size_t(li)], a, part.view});
          for (size_t i = block.size(); i > 1; --i) std::swap(block[i - 1], block[rng.below(i)]);
          expect.insert(expect.end(), block.begin(), block.end());
        }
      }
      const Schedule s = make_schedule(*p, row, seed);
      ASSERT_EQ(s.trials.size(), expect.size());
      for (size_t i = 0; i < expect.size(); ++i)
        ASSERT_EQ(s.trials[i].condition.describe(), expect[i].describe()) << "row " << row << ", trial " << i;
    }
}

TEST(AnyDesign, AConditionsFileIsTheDesign) {
  Result<Protocol> p = load_protocol(kProtocols / "conditions-example.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->factors.size(), 3u);
  EXPECT_EQ(p->factors[0].name, "geometry");
  EXPECT_EQ(p->factors[1].levels, (std::vector<std::string>{"marble", "skin1", "jade"}));  // first appearance
  EXPECT_EQ(p->trials_per_participant(), 8u * 3u);
  EXPECT_FALSE(p->conditions_csv.empty());
  // The hash covers the conditions file: the same TOML with another CSV is another protocol.
  TempDir dir;
  write_file(dir / "conditions-example.csv", "geometry,medium,light_angle\nbunny,marble,deg30\n");
  write_file(dir / "p.toml", test::read_file(kProtocols / "conditions-example.toml"));
  Result<Protocol> q = load_protocol(dir / "p.toml");
  ASSERT_TRUE(q.ok()) << q.error().message;
  EXPECT_NE(q->hash, p->hash);
  EXPECT_EQ(q->trials_per_participant(), 3u);
  // A stored protocol parses again from its text and its conditions, without the file.
  Result<Protocol> again = parse_protocol(p->text, "stored", {}, p->conditions_csv);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->hash, p->hash);
  const Schedule a = make_schedule(*p, 1, 5), b = make_schedule(*again, 1, 5);
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (size_t i = 0; i < a.trials.size(); ++i) EXPECT_EQ(a.trials[i].condition, b.trials[i].condition);
}

TEST(AnyDesign, BadDesignsAreRefusedNamingFileLineAndField) {
  TempDir dir;
  const std::string head = "[study]\nname = \"x\"\n[scale]\nvalues = [0, 1]\n";
  // A conditions file whose columns do not match the declared factors.
  write_file(dir / "c.csv", "medium,speed\nwax,slow\n");
  std::string m = refusal(head + "[factors]\nmedium = [\"wax\"]\n[design]\nconditions = \"c.csv\"\n", dir.path());
  EXPECT_NE(m.find("c.csv: line 1: the column 'speed' is not a factor of p.toml"), std::string::npos) << m;
  write_file(dir / "d.csv", "medium\nwax\n");
  m = refusal(head + "[factors]\nmedium = [\"wax\"]\nspeed = [\"slow\"]\n[design]\nconditions = \"d.csv\"\n", dir.path());
  EXPECT_NE(m.find("d.csv: line 1: no column for the factor 'speed'"), std::string::npos) << m;
  // A level used but not declared: the file, its line and the column.
  write_file(dir / "e.csv", "medium\nwax\nglass\n");
  m = refusal(head + "[factors]\nmedium = [\"wax\"]\n[design]\nconditions = \"e.csv\"\n", dir.path());
  EXPECT_NE(m.find("e.csv: line 3: column 'medium': 'glass' is not a level of the factor medium"), std::string::npos) << m;
  // A part naming a factor that does not exist, or a level that is not declared.
  m = refusal(head + "[factors]\nmedium = [\"wax\"]\n[[parts]]\nspeed = \"slow\"\n");
  EXPECT_NE(m.find("p.toml:8: parts[0].speed: 'speed' is not a factor"), std::string::npos) << m;
  m = refusal(head + "[factors]\nmedium = [\"wax\"]\n[[parts]]\nmedium = [\"milk\"]\n");
  EXPECT_NE(m.find("p.toml:8: parts[0].medium: 'milk' is not a level of factors.medium"), std::string::npos) << m;
  // A display profile with a zero viewing distance.
  m = refusal(head + "[factors]\nmedium = [\"wax\"]\n[display]\nwidth_cm = 53\ndistance_cm = 0\n");
  EXPECT_NE(m.find("p.toml:9: display.distance_cm: must be a length above 0 cm"), std::string::npos) << m;
  // Methods: a paired comparison of no factor, a match without a target for a level.
  m = refusal(head + "[factors]\nmedium = [\"wax\", \"milk\"]\n[response]\nmethod = \"paired\"\nfactor = \"speed\"\n");
  EXPECT_NE(m.find("p.toml:9: response.factor: 'speed' is not a factor"), std::string::npos) << m;
  m = refusal("[study]\nname = \"x\"\n[factors]\nref = [\"a\", \"b\"]\n[response]\nmethod = \"matching\"\n"
              "target_factor = \"ref\"\nparameters.rho_d = { min = 0, max = 1 }\ntargets.a = { sample = \"A\" }\n");
  EXPECT_NE(m.find("the level 'b' of ref has no target"), std::string::npos) << m;
  // The rating method needs its scale.
  m = refusal("[study]\nname = \"x\"\n[factors]\nmedium = [\"wax\"]\n");
  EXPECT_NE(m.find("scale.values"), std::string::npos) << m;
}

TEST(ParticipantInfo, TheFormIsCheckedFieldByField) {
  Result<Protocol> p = load_protocol(kProtocols / "slider-translucency.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->participant_info.size(), 3u);
  EXPECT_EQ(p->participant_info[0].name, "age");  // the order written
  auto ok = check_participant_info(*p, {{"age", "34"}, {"vision", "corrected"}});
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->at("handedness"), "");  // optional, left empty
  auto err = [&](std::map<std::string, std::string> given) {
    auto r = check_participant_info(*p, given);
    return r.ok() ? std::string() : r.error().message;
  };
  EXPECT_NE(err({{"vision", "normal"}}).find("slider-translucency.toml:31: participant_info.age (Age (years)): required, and left empty"),
            std::string::npos)
      << err({{"vision", "normal"}});
  EXPECT_NE(err({{"age", "17"}, {"vision", "normal"}}).find("17 is outside 18 to 99"), std::string::npos);
  EXPECT_NE(err({{"age", "3x"}, {"vision", "normal"}}).find("'3x' is not a whole number"), std::string::npos);
  EXPECT_NE(err({{"age", "30"}, {"vision", "blurry"}}).find("'blurry' is not one of normal, corrected, other"),
            std::string::npos);
  EXPECT_NE(err({{"age", "30"}, {"vision", "normal"}, {"shoe", "9"}}).find("'shoe' is not a participant_info field"),
            std::string::npos);
}

TEST(Display, AVisualAngleInPixels) {
  const Protocol p = parse("[study]\nname = \"x\"\n[scale]\nvalues = [0, 1]\n[factors]\nm = [\"a\"]\n"
                           "[display]\nwidth_cm = 53.0\nwidth_px = 1920\ndistance_cm = 57\nstimulus_deg = 10\n"
                           "lut = [0.0, 0.2, 1.0]\n");
  ASSERT_TRUE(p.display.set);
  // 2 x 57 cm x tan(5 deg) = 9.9738 cm of a 53 cm, 1920-pixel-wide screen.
  EXPECT_NEAR(p.display.pixels_for_degrees(10, 0), 2 * 57 * std::tan(5 * M_PI / 180) / 53 * 1920, 1e-9);
  EXPECT_NEAR(p.display.pixels_for_degrees(10, 0), 361.31, 0.01);
  EXPECT_EQ(p.display.lut.size(), 3u);
}

// Runs a simulated participant's whole session in-process.
void simulate(const Protocol& p, Store& store, const std::string& who, uint64_t seed, SessionLog* log = nullptr,
              const SessionOptions& options = {}) {
  Result<SessionRecord> rec = store.open_session(p, who, "simulated", options);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  SessionRunner runner(p, store, std::move(rec).value(), Presentation::Screen);
  runner.set_log(log);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(runner.next().ok());
  while (runner.stage() != Stage::Finished) {
    if (runner.stage() == Stage::Break) {
      ASSERT_TRUE(runner.next().ok());
      continue;
    }
    Status s = runner.respond(simulated_answer(p, *runner.current(), seed));
    ASSERT_TRUE(s.ok()) << s.error().message;
  }
}

const analysis::Table* table(const analysis::Analysis& a, const std::string& id) {
  for (const analysis::Table& t : a.design_tables)
    if (t.id == id) return &t;
  return nullptr;
}

TEST(Paired, EachPairInBothPositionsAndTheWrongChoiceRefused) {
  Result<Protocol> p = load_protocol(kProtocols / "paired-texture.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->trials_per_participant(), 48u);
  const Schedule s = make_schedule(*p, 0, 3);
  std::map<std::string, std::set<std::string>> orders;
  for (const Trial& t : s.trials) {
    EXPECT_EQ(t.condition.texture, t.first < t.second ? t.first + "|" + t.second : t.second + "|" + t.first);
    orders[t.condition.key()].insert(t.first + ">" + t.second);
  }
  EXPECT_EQ(orders.size(), 24u);
  for (const auto& [k, o] : orders) EXPECT_EQ(o.size(), 2u) << k;  // left and right, once each
  TempDir dir;
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  auto rec = (*st)->open_session(*p, "x", "headless", false);
  ASSERT_TRUE(rec.ok());
  SessionRunner runner(*p, **st, std::move(rec).value());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(runner.next().ok());
  Answer a;
  a.choice = "marble";
  EXPECT_FALSE(runner.respond(a).ok());
  a.choice = runner.current()->second;
  EXPECT_TRUE(runner.respond(a).ok());
}

TEST(Stats, PairedScalesAndBinomialIntervalsRecoverKnownValues) {
  // Thurstone Case V: proportions that are exactly Phi(S_i - S_j) give S back (mean 0).
  const std::vector<double> S = {-0.5, 0.0, 0.8};
  std::vector<std::vector<double>> w(3, std::vector<double>(3, 0.0));
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = 0; j < 3; ++j)
      if (i != j) w[i][j] = 1000.0 * analysis::normal_cdf(S[i] - S[j]);
  const std::vector<double> th = analysis::thurstone_case_v(w);
  const double mean = (S[0] + S[1] + S[2]) / 3;
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(th[i], S[i] - mean, 1e-6);
  // Bradley-Terry: wins in the model's own expected proportions give its worths back.
  const std::vector<double> pi = {1, 2, 4};
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = 0; j < 3; ++j)
      if (i != j) w[i][j] = 100.0 * pi[i] / (pi[i] + pi[j]);
  bool smoothed = true;
  const std::vector<double> bt = analysis::bradley_terry(w, &smoothed);
  EXPECT_FALSE(smoothed);
  const double lg = (std::log(1.0) + std::log(2.0) + std::log(4.0)) / 3;
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(bt[i], std::log(pi[i]) - lg, 1e-8);
  // A level that never wins: finite log worths, smoothed, the order kept.
  std::vector<std::vector<double>> z = {{0, 0}, {5, 0}};
  const std::vector<double> bz = analysis::bradley_terry(z, &smoothed);
  EXPECT_TRUE(smoothed);
  EXPECT_TRUE(std::isfinite(bz[0]) && std::isfinite(bz[1]));
  EXPECT_NEAR(bz[1] - bz[0], std::log(5.5 / 0.5), 1e-8);
  // Clopper-Pearson, against R's binom.test: 5 of 10 [0.187086, 0.812914]; 0 of 10 [0, 0.308497].
  const analysis::Interval a = analysis::clopper_pearson(5, 10), b = analysis::clopper_pearson(0, 10);
  EXPECT_NEAR(a.lo, 0.187086, 1e-6);
  EXPECT_NEAR(a.hi, 0.812914, 1e-6);
  EXPECT_EQ(b.lo, 0.0);
  EXPECT_NEAR(b.hi, 0.308497, 1e-6);
  EXPECT_NEAR(analysis::normal_quantile(0.975), 1.959964, 1e-6);
}

TEST(Paired, SimulatedObserversGiveTheirModelsScaleValues) {
  Result<Protocol> p = load_protocol(kProtocols / "paired-texture.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  TempDir dir;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    for (int i = 0; i < 40; ++i) simulate(*p, **st, "s" + std::to_string(i), 1000 + uint64_t(i));
  }
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db");
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_FALSE(a->paper_tables);
  const analysis::Table* scale = table(*a, "paired_scale");
  ASSERT_NE(scale, nullptr);
  // The observer chooses by impressions 0.9 SD apart per trial, the textures' effects +0.24 and
  // +0.18 over none (the additive model): Case V values are the effects / (0.9 sqrt 2), centred.
  const double k = 0.9 * std::sqrt(2.0);
  const std::vector<double> effect = {0.0, 0.24, 0.18};
  const double mean = (effect[0] + effect[1] + effect[2]) / 3;
  for (size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(scale->cells[i][0].value);
    EXPECT_NEAR(*scale->cells[i][0].value, (effect[i] - mean) / k, 0.06) << scale->rows[i];
  }
  // 40 x 48 comparisons, half of each pair's with the first level on the left: no position bias.
  const analysis::Table* props = table(*a, "paired_proportions");
  ASSERT_NE(props, nullptr);
  const analysis::Cell& bias = props->cells.back()[0];
  ASSERT_TRUE(bias.value);
  EXPECT_EQ(bias.stats.n, 40u * 48u);
  EXPECT_LT(bias.stats.ci_lo, 0.5);
  EXPECT_GT(bias.stats.ci_hi, 0.5);
}

TEST(Matching, TheTrajectoryIsStoredAndTheMeansAreTheTargets) {
  Result<Protocol> p = load_protocol(kProtocols / "matching-shader.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  TempDir dir;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    for (int i = 0; i < 12; ++i) simulate(*p, **st, "m" + std::to_string(i), 50 + uint64_t(i));
  }
  // One trial's stored adjustment: from the start values, one step at a time, to the final match.
  auto reader = StoreReader::open(dir / "s.db");
  ASSERT_TRUE(reader.ok());
  auto steps = (*reader)->adjustment(1, 0);
  ASSERT_TRUE(steps.ok());
  ASSERT_GE(steps->size(), 2u);
  EXPECT_EQ(steps->front().second.rfind("rho_d=0.5;rho_s=0.1", 0), 0u) << steps->front().second;
  for (size_t i = 1; i < steps->size(); ++i) EXPECT_GT((*steps)[i].first, (*steps)[i - 1].first);
  auto answers = (*reader)->answers(p->hash);
  auto params = (*reader)->parameters(p->hash);
  ASSERT_TRUE(answers.ok() && params.ok());
  const auto& final_params = params->at(answers->front().response_id);
  char last[256];
  std::snprintf(last, sizeof last, "rho_d=%.17g;rho_s=%.17g;alpha=%.17g", final_params.at("rho_d"), final_params.at("rho_s"),
                final_params.at("alpha"));
  EXPECT_EQ(steps->back().second, last);
  // The means per condition are the simulated targets within their intervals (12 observers x 2).
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db");
  ASSERT_TRUE(a.ok()) << a.error().message;
  const analysis::Table* t = table(*a, "matching");
  ASSERT_NE(t, nullptr);
  ASSERT_EQ(t->rows.size(), 10u);
  int inside = 0, cells = 0;
  for (size_t r = 0; r < t->rows.size(); ++r) {
    const std::string level = t->rows[r].substr(0, t->rows[r].find(' '));
    for (size_t c = 0; c < t->columns.size(); ++c) {
      const double target = p->matching.targets.at(level).simulate.at(t->columns[c]);
      const analysis::Cell& cell = t->cells[r][c];
      ASSERT_TRUE(cell.value);
      EXPECT_NEAR(*cell.value, target, 0.03) << t->rows[r] << " " << t->columns[c];
      inside += cell.stats.ci_lo <= target && target <= cell.stats.ci_hi;
      ++cells;
    }
  }
  EXPECT_GE(inside, cells * 8 / 10);  // 95 % intervals: most hold the target
}

TEST(Tables, MeansByAnyFactorFromKnownAnswers) {
  TempDir dir;
  write_file(dir / "p.toml", R"([study]
name = "by-factor"
[factors]
medium = ["wax", "milk"]
light = ["front", "back"]
[response]
method = "slider"
min = 0
max = 10
)");
  Result<Protocol> p = load_protocol(dir / "p.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  // Two participants; b rates wax/front twice (its mean first: 4).
  write_file(dir / "r.csv",
             "participant,medium,light,value\n"
             "a,wax,front,2\na,wax,back,6\na,milk,front,1\na,milk,back,3\n"
             "b,wax,front,4\nb,wax,back,8\nb,milk,front,5\nb,milk,back,7\n");
  auto rows = read_responses(*p, dir / "r.csv");
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    ASSERT_TRUE((*st)->import_rows(*p, *rows, "r.csv").ok());
  }
  analysis::AnalysisOptions o;
  o.by = {{"medium"}, {"medium", "light"}};
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db", o);
  ASSERT_TRUE(a.ok()) << a.error().message;
  const analysis::Table* m = table(*a, "by_medium");
  ASSERT_NE(m, nullptr);
  // wax: a (2+6)/2 = 4, b (4+8)/2 = 6 -> 5; milk: a 2, b 6 -> 4.
  EXPECT_DOUBLE_EQ(*m->cells[0][0].value, 5.0);
  EXPECT_DOUBLE_EQ(*m->cells[1][0].value, 4.0);
  EXPECT_EQ(m->cells[0][0].stats.n, 2u);
  EXPECT_NEAR(m->cells[0][0].stats.sd, std::sqrt(2.0), 1e-12);
  const analysis::Table* ml = table(*a, "by_medium_light");
  ASSERT_NE(ml, nullptr);
  EXPECT_DOUBLE_EQ(*ml->cells[0][0].value, 3.0);  // wax front
  EXPECT_DOUBLE_EQ(*ml->cells[0][1].value, 7.0);  // wax back: the row's largest
  EXPECT_TRUE(ml->cells[0][1].marked && !ml->cells[0][0].marked);
  EXPECT_DOUBLE_EQ(*ml->cells[1][0].value, 3.0);  // milk front
  EXPECT_DOUBLE_EQ(*ml->cells[1][1].value, 5.0);
  // --by a factor the protocol lacks is refused, naming it.
  o.by = {{"speed"}};
  Result<analysis::Analysis> bad = analysis::analyze(dir / "s.db", o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'speed' is not a factor of by-factor"), std::string::npos);
}

TEST(Tables, ValuesEqualAtThePrintedPrecisionAreATieAndBothMarked) {
  analysis::Table t;
  t.decimals = 2;
  t.rows = {"r"};
  t.columns = {"a", "b", "c"};
  t.cells.assign(1, std::vector<analysis::Cell>(3));
  // (0.1 + 0.2) + 0.3 and 0.3 + 0.2 + 0.1 differ in their last bit; both print 0.10 (/6).
  const double x = ((0.1 + 0.2) + 0.3) / 6, y = ((0.3 + 0.2) + 0.1) / 6;
  ASSERT_NE(x, y);
  t.cells[0][0].value = x;
  t.cells[0][1].value = y;
  t.cells[0][2].value = 0.05;
  analysis::mark_row_max(t);
  EXPECT_TRUE(t.cells[0][0].marked);
  EXPECT_TRUE(t.cells[0][1].marked);
  EXPECT_FALSE(t.cells[0][2].marked);
}

TEST(Counterbalancing, OnlyLiveSessionsTakeTheNextRowAndTheReportSaysWhenUnbalanced) {
  Result<Protocol> p = load_protocol(kProtocols / "printed-texture-study.toml");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->latin_rows(), 4);
  TempDir dir;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    // Three simulated sessions do not move the live participants' rows.
    for (int i = 0; i < 3; ++i) ASSERT_TRUE((*st)->open_session(*p, "sim" + std::to_string(i), "simulated", false).ok());
    std::vector<int> rows;
    for (int i = 0; i < 10; ++i) {
      auto rec = (*st)->open_session(*p, "live" + std::to_string(i), i % 2 ? "gui" : "headless", false);
      ASSERT_TRUE(rec.ok());
      rows.push_back(rec->schedule.latin_row);
    }
    EXPECT_EQ(rows, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
    // A row given, or the participant's number.
    SessionOptions o;
    o.latin_row = 2;
    auto given = (*st)->open_session(*p, "given", "gui", o);
    ASSERT_TRUE(given.ok());
    EXPECT_EQ(given->schedule.latin_row, 2);
    EXPECT_EQ(*latin_row_for("P07"), 6);
    EXPECT_FALSE(latin_row_for("anon").ok());
  }
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db");
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_FALSE(a->balanced);
  // 11 live: rows 0..9 and 2 -> per row (mod 4): 3, 3, 3, 2.
  EXPECT_NE(a->balance.find("11 live participant(s) on 4 Latin-square rows (3, 3, 3, 2): the block order is unbalanced; 1 "
                            "more participant(s)"),
            std::string::npos)
      << a->balance;
  EXPECT_NE(a->balance.find("3 simulated or imported session(s) are not counted"), std::string::npos);
}

TEST(SessionFiles, AWideCsvRowPerTrialAndAnEventLogThatResumeAppends) {
  Result<Protocol> p = load_protocol(kProtocols / "slider-translucency.toml");
  ASSERT_TRUE(p.ok());
  TempDir dir;
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  SessionOptions o;
  o.info = {{"age", "30"}, {"vision", "normal"}};
  auto rec = (*st)->open_session(*p, "p-01", "headless", o);
  ASSERT_TRUE(rec.ok());
  std::filesystem::path csv;
  {
    auto files = SessionFiles::open(*p, *rec, dir / "data");
    ASSERT_TRUE(files.ok()) << files.error().message;
    csv = (*files)->csv_path();
    // Psych-DS's keyword rule: letters and digits in each value.
    EXPECT_EQ(csv.filename().string(), "study-sliderTranslucency_subject-p01_session-1_data.csv");
    SessionRunner runner(*p, **st, *rec);
    runner.set_log(files->get());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(runner.next().ok());
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(runner.respond(simulated_answer(*p, *runner.current(), 9)).ok());
    runner.pause();
    runner.resume();
    ASSERT_TRUE(runner.abort().ok());
  }
  // Resumed: the same files, appended.
  auto again = (*st)->open_session(*p, "p-01", "headless", SessionOptions{});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->answered.size(), 5u);
  {
    auto files = SessionFiles::open(*p, *again, dir / "data");
    ASSERT_TRUE(files.ok());
    SessionRunner runner(*p, **st, *again);
    runner.set_log(files->get());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(runner.next().ok());
    while (runner.stage() != Stage::Finished) {
      if (runner.stage() == Stage::Break) {
        ASSERT_TRUE(runner.next().ok());
        continue;
      }
      ASSERT_TRUE(runner.respond(simulated_answer(*p, *runner.current(), 9)).ok());
    }
  }
  Result<CsvTable> t = read_csv(csv);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->header, SessionFiles::columns(*p));
  ASSERT_EQ(t->rows.size(), 48u);  // one header, one row per trial, none twice
  std::set<std::string> trials;
  const size_t trial_col = 2, seed_col = size_t(std::find(t->header.begin(), t->header.end(), "seed") - t->header.begin());
  const size_t hash_col = size_t(std::find(t->header.begin(), t->header.end(), "protocol_sha256") - t->header.begin());
  for (const auto& row : t->rows) {
    trials.insert(row[trial_col]);
    EXPECT_EQ(row[hash_col], p->hash);
    EXPECT_EQ(row[seed_col].size(), 16u);
  }
  EXPECT_EQ(trials.size(), 48u);
  const std::string events = test::read_file(std::filesystem::path(csv.string()).replace_filename(
      "study-sliderTranslucency_subject-p01_session-1_events.tsv"));
  for (const char* e : {"\topen\t", "\ttrial\t", "\tpause\t", "\tresume\t", "\tabort\t", "\tbreak\t", "\tfinished\t"})
    EXPECT_NE(events.find(e), std::string::npos) << e;
  EXPECT_EQ(events.find("time_utc"), events.rfind("time_utc"));  // one header
  // The participant's form, stored once, exported as participants.tsv.
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db");
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(analysis::participants_tsv(*a), "participant_id\tage\tvision\thandedness\np-01\t30\tnormal\tn/a\n");
}

TEST(PsychDs, FileNamesPassTheKeywordRuleAndEveryColumnIsDescribed) {
  Result<Protocol> p = load_protocol(kProtocols / "printed-texture-study.toml");
  ASSERT_TRUE(p.ok());
  TempDir dir;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    simulate(*p, **st, "p01", 4);
  }
  Result<analysis::Analysis> a = analysis::analyze(dir / "s.db");
  ASSERT_TRUE(a.ok());
  auto files = analysis::write_psych_ds(dir / "s.db", *a, dir / "ds");
  ASSERT_TRUE(files.ok()) << files.error().message;
  const std::string name = files->at(1).filename().string();
  // Psych-DS: keyword-value pairs (keywords lowercase letters, values letters and digits), "_",
  // then "data.csv".
  auto psychds = [](const std::string& n) {
    const std::string tail = "data.csv";
    if (n.size() <= tail.size() || n.compare(n.size() - tail.size(), tail.size(), tail) != 0) return false;
    const std::string pairs = n.substr(0, n.size() - tail.size());
    size_t at = 0;
    int count = 0;
    while (at < pairs.size()) {
      const size_t dash = pairs.find('-', at), end = pairs.find('_', at);
      if (dash == std::string::npos || end == std::string::npos || dash > end || dash == at || end == dash + 1) return false;
      for (size_t i = at; i < dash; ++i)
        if (!std::islower(static_cast<unsigned char>(pairs[i]))) return false;
      for (size_t i = dash + 1; i < end; ++i)
        if (!std::isalnum(static_cast<unsigned char>(pairs[i]))) return false;
      at = end + 1;
      ++count;
    }
    return count > 0;
  };
  EXPECT_TRUE(psychds(name)) << name;
  EXPECT_FALSE(psychds("study-printed-texture-study_data.csv"));  // the old name: hyphens in a value
  EXPECT_EQ(name, "study-printedTextureStudy_data.csv");
  const nlohmann::json d = nlohmann::json::parse(test::read_file(dir / "ds" / "dataset_description.json"));
  const std::vector<std::string> cols = StoreReader::response_columns(*p);
  ASSERT_EQ(d["variableMeasured"].size(), cols.size());
  for (size_t i = 0; i < cols.size(); ++i) {
    const nlohmann::json& v = d["variableMeasured"][i];
    EXPECT_EQ(v["@type"], "PropertyValue");
    EXPECT_EQ(v["name"], cols[i]);
    EXPECT_TRUE(v.contains("description") && !v["description"].get<std::string>().empty()) << cols[i];
  }
  EXPECT_EQ(d["variableMeasured"][8]["description"], "factor geometry (levels: dragon, bunny, buddha, armadillo)");
}

}  // namespace
}  // namespace lucent::experiment
