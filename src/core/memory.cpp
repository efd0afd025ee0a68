#include "core/memory.h"
#include "core/platform.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace lucent {

namespace {

uint64_t parse_size(const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (!(v > 0) || end == text) return 0;
  double scale = 1;
  if (*end == 'K' || *end == 'k') scale = 1024.0;
  if (*end == 'M' || *end == 'm') scale = 1024.0 * 1024.0;
  if (*end == 'G' || *end == 'g') scale = 1024.0 * 1024.0 * 1024.0;
  return uint64_t(v * scale);
}

uint64_t available_memory() { return platform::available_memory_bytes(); }

}  // namespace

uint64_t memory_budget() {
  const uint64_t machine = available_memory();
  const char* env = std::getenv("LUCENT_MAX_MEMORY");
  const uint64_t asked = env ? parse_size(env) : 0;
  if (asked == 0) return machine;
  return machine == 0 ? asked : std::min(machine, asked);
}

std::string format_bytes(uint64_t bytes) {
  char buf[64];
  const double b = double(bytes);
  if (b >= 1024.0 * 1024.0 * 1024.0) std::snprintf(buf, sizeof buf, "%.1f GiB", b / (1024.0 * 1024.0 * 1024.0));
  else std::snprintf(buf, sizeof buf, "%.0f MiB", b / (1024.0 * 1024.0));
  return buf;
}

Status check_memory(const std::string& subject, const std::string& job, uint64_t need) {
  const uint64_t budget = memory_budget();
  if (budget == 0 || need <= budget) return {};
  return Error::runtime(subject + ": " + job + " needs about " + format_bytes(need) + " of memory; " + format_bytes(budget) +
                        " may be used (the memory available now, or LUCENT_MAX_MEMORY); refused before starting");
}

}  // namespace lucent
