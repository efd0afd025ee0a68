// `lucent session` and `lucent import`: thin shells over the session runner and the store.
// The headless driver here and the window (session_window.cpp) call the same SessionRunner.
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "app/cli.h"
#include "core/resources.h"
#include "app/session_window.h"
#include "core/hash.h"
#include "experiment/responses_csv.h"
#include "experiment/session.h"
#include "experiment/session_files.h"

namespace lucent::cli {

using namespace lucent::experiment;

namespace {

struct Opened {
  Protocol protocol;
  std::unique_ptr<Store> store;
};

Result<Opened> open_protocol_and_db(const Args& args) {
  Result<Protocol> p = load_protocol(find_resource(args.positional[0]));
  if (!p) return p.error();
  auto db = args.value("db");
  if (!db) return Error::bad_input("--db DB is required (the SQLite file that keeps every response)");
  Result<std::unique_ptr<Store>> store = Store::open(*db);
  if (!store) return store.error();
  return Opened{std::move(p).value(), std::move(store).value()};
}

// --info key=value,key=value, checked against the protocol's participant_info fields. A simulated
// observer without --info fills the form itself (the first option, the lowest number, "simulated").
Result<std::map<std::string, std::string>> participant_form(const Args& args, const Protocol& p, bool simulate) {
  std::map<std::string, std::string> given;
  if (auto info = args.value("info")) {
    std::stringstream ss(*info);
    for (std::string item; std::getline(ss, item, ',');) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        return Error::bad_input("--info: '" + item + "' is not key=value").with_setting("info");
      given[item.substr(0, eq)] = item.substr(eq + 1);
    }
  } else if (simulate) {
    for (const InfoField& f : p.participant_info)
      given[f.name] = f.type == "choice" ? f.options.front()
                      : f.type == "text" ? "simulated"
                                         : std::to_string(long(std::max(f.min > -1e299 ? f.min : 0.0, 0.0)));
  }
  return check_participant_info(p, given);
}

// The session's options from the command line: --rerun, --seed, --latin-row, the form.
Result<SessionOptions> session_options(const Args& args, const Protocol& p, const std::string& participant,
                                       const std::map<std::string, std::string>& info) {
  SessionOptions o;
  o.rerun = args.flag("rerun");
  o.info = info;
  if (args.value("seed")) {
    Result<long> s = args.integer("seed", 0, 0, 1L << 62);
    if (!s) return s.error();
    o.seed = uint64_t(*s);
  }
  if (auto row = args.value("latin-row")) {
    if (*row == "participant") {
      Result<int> r = latin_row_for(participant);
      if (!r) return r.error();
      o.latin_row = *r;
    } else {
      Result<long> r = args.integer("latin-row", 0, 0, 1000000);
      if (!r) return r.error();
      o.latin_row = int(*r);
    }
  }
  (void)p;
  return o;
}

int run_headless(const Args& args, Opened& o, const std::string& participant) {
  const bool simulate = args.value("simulate").has_value();
  Result<long> sim_seed = args.integer("simulate", 0, 0, 1L << 62);
  if (!sim_seed) return report(sim_seed.error());
  Result<std::map<std::string, std::string>> form = participant_form(args, o.protocol, simulate);
  if (!form) return report(form.error());
  Result<SessionOptions> opts = session_options(args, o.protocol, participant, *form);
  if (!opts) return report(opts.error());
  // Answers by condition, from the responses file (the import format), for this participant.
  std::map<std::string, std::vector<Store::ImportRow>> answers;
  if (!simulate) {
    auto file = args.value("responses");
    if (!file) return report(Error::bad_input("--headless needs --responses FILE.csv or --simulate SEED"));
    Result<std::vector<Store::ImportRow>> rows = read_responses(o.protocol, *file);
    if (!rows) return report(rows.error());
    for (Store::ImportRow& r : *rows)
      if (r.participant == participant) answers[r.condition.describe()].push_back(r);
    if (answers.empty())
      return report(Error::bad_input(*file + ": no rows for participant '" + participant + "'"));
  }
  Result<SessionRecord> rec = o.store->open_session(o.protocol, participant, simulate ? "simulated" : "headless", *opts);
  if (!rec) return report(rec.error());
  const bool resumed = !rec->answered.empty();
  Result<std::unique_ptr<SessionFiles>> files = open_session_files(args, o.protocol, *rec, *args.value("db"));
  if (!files) return report(files.error());
  SessionRunner runner(o.protocol, *o.store, std::move(rec).value());
  runner.set_log(files->get());
  std::printf("session %lld: participant %s, %s (%s), %d trials, Latin-square row %d%s\n",
              static_cast<long long>(runner.record().id), participant.c_str(), o.protocol.name.c_str(),
              method_name(o.protocol.method), runner.total(), runner.record().schedule.latin_row,
              resumed ? (", resumed at " + std::to_string(runner.answered()) + " answered").c_str() : "");
  std::fflush(stdout);  // progress is visible even if the process is killed
  for (int i = 0; i < 3; ++i)
    if (Status s = runner.next(); !s) return report(s.error());  // welcome, instructions, training
  std::map<std::string, std::set<size_t>> used;
  while (runner.stage() != Stage::Finished) {
    if (runner.stage() == Stage::Break) {
      if (Status s = runner.next(); !s) return report(s.error());
      continue;
    }
    const Trial& t = *runner.current();
    Answer answer;
    if (simulate) {
      // One observer per seed and participant: the same seed simulates a different person per ID.
      answer = simulated_answer(o.protocol, t, mix64(uint64_t(*sim_seed)) ^ Fnv1a().add(participant.data(), participant.size()).h);
    } else {
      auto& list = answers[t.condition.describe()];
      std::set<size_t>& taken = used[t.condition.describe()];
      // Repetition r of a condition takes the file's r-th row for it, or its first row not yet
      // taken (repetitions are shuffled within their block).
      size_t skip = size_t(t.repetition);
      if (skip >= list.size() || taken.count(skip))
        for (skip = 0; skip < list.size() && taken.count(skip); ++skip) {
        }
      if (skip >= list.size())
        return report(Error::bad_input(*args.value("responses") + (o.protocol.method == Method::Slider ? ": no value for trial " : ": no rating for trial ") + std::to_string(t.index) +
                                       " (" + t.condition.describe() + ", repetition " +
                                       std::to_string(t.repetition + 1) + "); the session stops here and resumes later"));
      taken.insert(skip);
      if (list[skip].value) answer.value = list[skip].value;
      else answer.rating = list[skip].rating;
      answer.rt_ms = list[skip].rt_ms;
    }
    if (Status s = runner.respond(answer); !s) return report(s.error());
    if (runner.answered() % 20 == 0 || runner.stage() == Stage::Finished)
      std::printf("  %d / %d answered\n", runner.answered(), runner.total()), std::fflush(stdout);
  }
  std::printf("finished: %d responses stored in %s\n", runner.answered(), o.store->path().c_str());
  std::printf("session files: %s, %s\n", (*files)->csv_path().c_str(), (*files)->events_path().c_str());
  if (!(*files)->error().empty()) std::fprintf(stderr, "lucent session: warning: %s\n", (*files)->error().c_str());
  return kOk;
}

}  // namespace

int run_session(const Args& args) {
  auto participant = args.value("participant");
  if (!participant || participant->empty()) return report(Error::bad_input("--participant ID is required"));
  Result<Opened> o = open_protocol_and_db(args);
  if (!o) return report(o.error());
  if (args.flag("headless") || args.value("simulate")) return run_headless(args, *o, *participant);
  // In the window the form is asked on the first screen, unless --info gave it.
  std::map<std::string, std::string> info;
  if (args.value("info")) {
    Result<std::map<std::string, std::string>> form = participant_form(args, o->protocol, false);
    if (!form) return report(form.error());
    info = *form;
  }
  Result<SessionOptions> opts = session_options(args, o->protocol, *participant, info);
  if (!opts) return report(opts.error());
  return run_session_window(args, o->protocol, *o->store, *participant, *opts, args.value("info").has_value(), *args.value("db"));
}

int run_import(const Args& args) {
  auto csv = args.value("csv");
  if (!csv) return report(Error::bad_input("--csv FILE is required"));
  Result<Opened> o = open_protocol_and_db(args);
  if (!o) return report(o.error());
  Result<std::vector<Store::ImportRow>> rows = read_responses(o->protocol, *csv);
  if (!rows) return report(rows.error());
  if (Status s = o->store->import_rows(o->protocol, *rows, *csv); !s) return report(s.error());
  std::map<std::string, int> per;
  for (const auto& r : *rows) ++per[r.participant];
  std::printf("imported %zu responses of %zu participants into %s\n", rows->size(), per.size(), o->store->path().c_str());
  return kOk;
}

}  // namespace lucent::cli
