// The long format for responses gathered elsewhere (paper forms, another runner) and for
// headless sessions: one row per rating, with a header naming the columns.
//
//   participant,<every factor>,rating (or value, for a slider)[,trial][,timestamp][,rt_ms]
//   (the 2023 protocol: participant,geometry,texture,lighting,area,view,rating)
//
// Every row is checked against the protocol; a file with any bad row is refused whole, with the
// line number of each problem (up to 20 listed).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/result.h"
#include "experiment/protocol.h"
#include "experiment/store.h"

namespace lucent::experiment {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // the file line of each row
};

// RFC 4180: commas, double-quoted fields with "" for a quote, CRLF or LF.
// Header names lose their spaces (and a spreadsheet's byte-order mark).
Result<CsvTable> read_csv(const std::filesystem::path& path);
Result<CsvTable> parse_csv(const std::string& text, const std::string& source);

Result<std::vector<Store::ImportRow>> read_responses(const Protocol& protocol, const std::filesystem::path& path);

// True when the protocol has this condition in one of its parts.
bool protocol_has(const Protocol& protocol, const Condition& c);

}  // namespace lucent::experiment
