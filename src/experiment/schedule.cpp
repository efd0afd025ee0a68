#include "experiment/schedule.h"

#include <cmath>

namespace lucent::experiment {

std::vector<std::vector<int>> balanced_latin_square(int n) {
  std::vector<std::vector<int>> rows;
  if (n <= 0) return rows;
  // First row 0, 1, n-1, 2, n-2, ...; row r adds r to every entry (mod n).
  std::vector<int> first;
  for (int i = 0, lo = 1, hi = n - 1; i < n; ++i) {
    if (i == 0) first.push_back(0);
    else if (i % 2 == 1) first.push_back(lo++);
    else first.push_back(hi--);
  }
  for (int r = 0; r < n; ++r) {
    std::vector<int> row;
    for (int v : first) row.push_back((v + r) % n);
    rows.push_back(row);
  }
  if (n % 2 == 1) {
    for (int r = 0; r < n; ++r) rows.push_back(std::vector<int>(rows[size_t(r)].rbegin(), rows[size_t(r)].rend()));
  }
  return rows;
}

uint64_t default_seed(const Protocol& protocol, const std::string& participant) {
  // FNV-1a of the protocol text's FNV-1a hex (the protocol hash before it became SHA-256) and the
  // participant: every participant's order stays the one earlier versions gave.
  const std::string h = fnv1a_hex(fnv1a_hex(protocol.text) + "\n" + participant);
  return std::stoull(h, nullptr, 16);
}

Schedule make_schedule(const Protocol& p, int latin_row, uint64_t seed) {
  Schedule s;
  s.seed = seed;
  s.latin_row = latin_row;
  SplitMix64 rng{seed};
  int block = 0;
  const Factor* block_factor = p.block_by.empty() ? nullptr : p.factor(p.block_by);
  for (const ConditionGroup& part : p.parts) {
    // The part's blocks: the block factor's levels it holds, in their declared order.
    std::vector<std::string> blocks;
    if (block_factor) {
      for (const std::string& l : block_factor->levels)
        for (const Condition& c : part.conditions)
          if (c.level(block_factor->name) == l) {
            blocks.push_back(l);
            break;
          }
    } else {
      blocks.push_back("");
    }
    std::vector<int> order;
    if (p.counterbalance && blocks.size() > 1) {
      const auto square = balanced_latin_square(int(blocks.size()));
      order = square[size_t(latin_row) % square.size()];
    } else {
      for (size_t i = 0; i < blocks.size(); ++i) order.push_back(int(i));
    }
    for (int bi : order) {
      std::vector<Trial> trials;
      for (int rep = 0; rep < part.repetitions; ++rep)
        for (const Condition& c : part.conditions) {
          if (block_factor && c.level(block_factor->name) != blocks[size_t(bi)]) continue;
          Trial t{0, block, rep, c, "", ""};
          if (p.method == Method::Paired) {
            const std::string pair = c.level(p.paired.factor);
            const size_t bar = pair.find('|');
            t.first = pair.substr(0, bar);
            t.second = pair.substr(bar + 1);
            // The side a condition starts on is drawn from the seed and the condition; the
            // repetitions alternate from there.
            SplitMix64 side{seed ^ Fnv1a().add(c.key().data(), c.key().size()).h};
            if ((side.next() & 1u) ^ (unsigned(rep) & 1u)) std::swap(t.first, t.second);
          }
          trials.push_back(std::move(t));
        }
      if (p.shuffle_within_block)
        for (size_t i = trials.size(); i > 1; --i) std::swap(trials[i - 1], trials[rng.below(i)]);  // Fisher-Yates
      for (Trial& t : trials) {
        t.index = int(s.trials.size());
        s.trials.push_back(std::move(t));
      }
      ++block;
    }
  }
  return s;
}

}  // namespace lucent::experiment
