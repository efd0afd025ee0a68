// The experimenter's override of the metric's choice: any candidate of a selection folder made
// texture 1 or 2, with a record of what the metric had chosen, so a set built from the folder
// says whose choice it prints.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/result.h"

namespace lucent::textures {

// The candidates' names in `dir`/scores.csv, in its row order.
Result<std::vector<std::string>> candidate_names(const std::filesystem::path& dir);

// Makes candidate `name` texture `k` (1 or 2) of the selection in `dir`: textureK.png becomes a
// copy of textures/NAME.png (written whole or not at all), and override.json gains an entry with
// the candidate, the time (UTC, ISO 8601) and the candidate selection.json had chosen.
Status override_texture(const std::filesystem::path& dir, int k, const std::string& name);

}  // namespace lucent::textures
