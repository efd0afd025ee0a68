// The tables for a database of a million responses: 8334 simulated participants x the 120 trials
// of the shipped protocol, built once (about a minute), then analyze() timed. Goal: under 1 s.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "analysis/tables.h"
#include "experiment/schedule.h"
#include "experiment/session.h"
#include "experiment/store.h"

namespace {

using namespace lucent;

const std::filesystem::path& big_db() {
  static const std::filesystem::path path = [] {
    const std::filesystem::path db = std::filesystem::temp_directory_path() / "lucent-bench-1M.db";
    const std::filesystem::path protocol = std::filesystem::path(LUCENT_SOURCE_DIR) / "protocols/printed-texture-study.toml";
    if (std::filesystem::exists(db)) return db;
    auto p = experiment::load_protocol(protocol);
    if (!p) std::abort();
    std::vector<experiment::Store::ImportRow> rows;
    rows.reserve(1000080);
    const experiment::Schedule s = experiment::make_schedule(*p, 0, 1);
    for (int person = 0; person < 8334; ++person) {
      char id[16];
      std::snprintf(id, sizeof id, "p%05d", person);
      for (const experiment::Trial& t : s.trials)
        rows.push_back({id, t.condition, experiment::simulated_rating(*p, t, uint64_t(person)), t.index, "", 800.0, 0});
    }
    const std::filesystem::path tmp = db.string() + ".building";
    std::filesystem::remove(tmp);
    auto st = experiment::Store::open(tmp);
    if (!st || !(*st)->import_rows(*p, rows, "bench")) std::abort();
    st->reset();
    std::filesystem::rename(tmp, db);
    return db;
  }();
  return path;
}

void BM_TablesOfAMillionResponses(benchmark::State& state) {
  const auto& db = big_db();
  for (auto _ : state) {
    Result<analysis::Analysis> a = analysis::analyze(db);
    if (!a) state.SkipWithError(a.error().message.c_str());
    benchmark::DoNotOptimize(a);
  }
  state.counters["responses"] = 1000080;
}
BENCHMARK(BM_TablesOfAMillionResponses)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
