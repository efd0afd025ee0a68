// Memory bounds: a job that would need more memory than it may use is refused before it starts,
// with the estimate and the bound in the message, instead of being killed half-way.
#pragma once

#include <cstdint>
#include <string>

#include "core/result.h"

namespace lucent {

// What a job may use: the machine's available memory (MemAvailable) when asked, or the
// environment's LUCENT_MAX_MEMORY (bytes, or with a K, M or G suffix: powers of 1024) when that
// is set and smaller. 0 when neither is known (no bound).
uint64_t memory_budget();

// "3.2 GiB", "640 MiB".
std::string format_bytes(uint64_t bytes);

// Refused when `need` exceeds the budget: "<subject>: <job> needs about X; Y may be used (...)".
Status check_memory(const std::string& subject, const std::string& job, uint64_t need);

}  // namespace lucent
