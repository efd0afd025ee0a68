// A participant's trial order: blocks by the protocol's block factor within each part (lighting
// in the 2023 study), the block order from a balanced Latin square row, trials shuffled within a
// block from a recorded seed; in a paired comparison, which level is shown first (left)
// alternates over a condition's repetitions from a side drawn per condition. The same
// protocol, row and seed give the same schedule on every machine (own RNG, no std::
// distributions, whose output differs between standard libraries).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/hash.h"
#include "experiment/protocol.h"

namespace lucent::experiment {

struct Trial {
  int index = 0;       // 0-based position in the session
  int block = 0;       // 0-based, in presentation order
  int repetition = 0;  // 0-based
  Condition condition;
  // Paired comparison: the compared factor's level shown first (left) and second (right).
  std::string first, second;
};

struct Schedule {
  uint64_t seed = 0;
  int latin_row = 0;
  std::vector<Trial> trials;
};

// Rows of a balanced Latin square of order n: each level appears once in every position and
// follows every other level exactly once (n rows for even n; 2n rows for odd n, each row and its
// reverse).
std::vector<std::vector<int>> balanced_latin_square(int n);

Schedule make_schedule(const Protocol& protocol, int latin_row, uint64_t seed);

// A seed that depends only on the protocol and the participant, so that a resumed or re-created
// schedule is the same.
uint64_t default_seed(const Protocol& protocol, const std::string& participant);

using ::lucent::SplitMix64;  // core/hash.h

}  // namespace lucent::experiment
