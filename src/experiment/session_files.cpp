#include "experiment/session_files.h"
#include "core/platform.h"


#include <cctype>
#include <cstdio>

#include "core/sha256.h"
#include "core/version.h"

namespace lucent::experiment {

std::string psychds_value(const std::string& s) {
  std::string out;
  bool upper = false;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out += upper && !out.empty() ? char(std::toupper(static_cast<unsigned char>(c))) : c;
      upper = false;
    } else {
      upper = true;
    }
  }
  return out.empty() ? "x" : out;
}

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::vector<std::string> SessionFiles::columns(const Protocol& p) {
  std::vector<std::string> cols = {"participant_id", "session", "trial", "block", "repetition"};
  for (const Factor& f : p.factors) cols.push_back(f.name);
  if (p.method == Method::Paired) cols.insert(cols.end(), {"first", "second", "choice", "chose_second"});
  else if (p.method == Method::Rating) cols.push_back("rating");
  else if (p.method == Method::Slider) cols.push_back("value");
  for (const MatchParameter& m : p.matching.parameters) cols.push_back("matched_" + m.name);
  if (p.method == Method::Matching) cols.push_back("adjustment_steps");
  cols.insert(cols.end(), {"rt_ms", "onset", "answered_at", "seed", "latin_row", "protocol_sha256", "app_version",
                           "stimulus_set_manifest_sha256"});
  return cols;
}

Result<std::unique_ptr<SessionFiles>> SessionFiles::open(const Protocol& p, const SessionRecord& rec,
                                                         const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir, ec))
    return Error::bad_input(dir.string() + ": cannot create the session files' folder").with_setting("data-dir");
  std::unique_ptr<SessionFiles> f(new SessionFiles());
  f->protocol_ = &p;
  f->record_ = rec;
  char seed_hex[17];
  std::snprintf(seed_hex, sizeof seed_hex, "%016llx", static_cast<unsigned long long>(rec.schedule.seed));
  f->seed_hex_ = seed_hex;
  if (p.screen_set) {
    if (Result<std::string> h = sha256_file(*p.screen_set / "manifest.json"); h) f->set_hash_ = *h;
  }
  const std::string stem = "study-" + psychds_value(p.name) + "_subject-" + psychds_value(rec.participant) + "_session-" +
                           std::to_string(rec.number);
  f->csv_path_ = dir / (stem + "_data.csv");
  f->events_path_ = dir / (stem + "_events.tsv");
  const bool csv_new = !std::filesystem::exists(f->csv_path_, ec) || std::filesystem::file_size(f->csv_path_, ec) == 0;
  const bool events_new = !std::filesystem::exists(f->events_path_, ec) || std::filesystem::file_size(f->events_path_, ec) == 0;
  f->csv_ = std::fopen(f->csv_path_.c_str(), "ab");
  if (!f->csv_) return Error::bad_input(f->csv_path_.string() + ": cannot write the session's CSV").with_setting("data-dir");
  f->events_ = std::fopen(f->events_path_.c_str(), "ab");
  if (!f->events_) return Error::bad_input(f->events_path_.string() + ": cannot write the event log").with_setting("data-dir");
  if (csv_new) {
    std::string header;
    for (const std::string& c : columns(p)) header += (header.empty() ? "" : ",") + c;
    f->write(f->csv_, header + "\n", f->csv_path_);
  }
  if (events_new) f->write(f->events_, "time_utc\tt_ms\tevent\tdetail\n", f->events_path_);
  f->event("open", std::string(rec.answered.empty() ? "new" : "resumed") + " session " + std::to_string(rec.number) +
                       " of " + p.name + ", " + std::to_string(rec.answered.size()) + " of " +
                       std::to_string(rec.schedule.trials.size()) + " answered");
  return f;
}

SessionFiles::~SessionFiles() {
  if (csv_) std::fclose(csv_);
  if (events_) std::fclose(events_);
}

void SessionFiles::write(std::FILE* f, const std::string& line, const std::filesystem::path& path) {
  // Each line synced, as the database's commit is: a crash loses nothing the database kept.
  if (std::fwrite(line.data(), 1, line.size(), f) != line.size() || !platform::sync_file(f)) {
    if (error_.empty()) error_ = path.string() + ": a write failed (the database keeps every response)";
  }
}

void SessionFiles::response(const Trial& t, const Response& r) {
  const Protocol& p = *protocol_;
  std::vector<std::string> v = {record_.participant, std::to_string(record_.number), std::to_string(t.index),
                                std::to_string(t.block), std::to_string(t.repetition)};
  for (const Factor& f : p.factors) v.push_back(t.condition.level(f.name));
  if (p.method == Method::Paired) {
    v.insert(v.end(), {t.first, t.second, r.choice, r.choice == t.second ? "1" : "0"});
  } else if (p.method == Method::Rating) {
    v.push_back(r.rating ? std::to_string(*r.rating) : "NA");
  } else if (p.method == Method::Slider) {
    v.push_back(r.value ? num(*r.value) : "NA");
  }
  for (const MatchParameter& m : p.matching.parameters) {
    std::string x = "NA";
    for (const auto& [name, value] : r.parameters)
      if (name == m.name) x = num(value);
    v.push_back(x);
  }
  if (p.method == Method::Matching) v.push_back(std::to_string(r.trajectory.size()));
  v.insert(v.end(), {r.rt_ms >= 0 ? num(r.rt_ms) : "NA", r.shown_at.empty() ? "NA" : r.shown_at, r.answered_at, seed_hex_,
                     std::to_string(record_.schedule.latin_row), p.hash, std::string(kVersion),
                     set_hash_.empty() ? "NA" : set_hash_});
  std::string line;
  for (const std::string& x : v) line += (line.empty() ? "" : ",") + csv_field(x);
  write(csv_, line + "\n", csv_path_);
}

void SessionFiles::event(const std::string& kind, const std::string& detail) {
  const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  std::string d = detail;
  for (char& c : d)
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", t);
  write(events_, utc_now() + "\t" + buf + "\t" + kind + "\t" + d + "\n", events_path_);
}

}  // namespace lucent::experiment
