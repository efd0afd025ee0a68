// The files researchers expect beside the database (which stays the source of truth): a wide CSV
// per session, one row per trial written and synced as each response is committed (every factor,
// the response, RT, onset, the session's seed and Latin-square row, the protocol's hash, the
// app's version, the stimulus set manifest's hash), and a timestamped event log (stage changes,
// key presses, pauses, breaks, dropped frames). File names follow Psych-DS's keyword rule
// (study-NAME_subject-ID_session-N_data.csv; values keep letters and digits only).
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "experiment/session.h"

namespace lucent::experiment {

// A Psych-DS keyword value: letters and digits only ("printed-texture-study" -> "printedTextureStudy").
std::string psychds_value(const std::string& s);

class SessionFiles : public SessionLog {
 public:
  ~SessionFiles() override;
  // Opens (or, on a resumed session, appends to) the session's files in `dir`.
  static Result<std::unique_ptr<SessionFiles>> open(const Protocol& p, const SessionRecord& rec,
                                                    const std::filesystem::path& dir);
  void response(const Trial& trial, const Response& r) override;
  void event(const std::string& kind, const std::string& detail) override;
  const std::filesystem::path& csv_path() const { return csv_path_; }
  const std::filesystem::path& events_path() const { return events_path_; }
  // The first write that failed ("" when none): the database has the response regardless.
  const std::string& error() const { return error_; }
  static std::vector<std::string> columns(const Protocol& p);

 private:
  SessionFiles() = default;
  void write(std::FILE* f, const std::string& line, const std::filesystem::path& path);
  const Protocol* protocol_ = nullptr;
  SessionRecord record_;
  std::string set_hash_, seed_hex_;
  std::filesystem::path csv_path_, events_path_;
  std::FILE* csv_ = nullptr;
  std::FILE* events_ = nullptr;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::string error_;
};

}  // namespace lucent::experiment
