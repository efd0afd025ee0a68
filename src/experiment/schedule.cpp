#include "experiment/schedule.h"

#include <cmath>

namespace lucent::experiment {

std::string Condition::describe() const {
  return geometry + " / " + texture + " / " + lighting + " / " + area + " / " + view;
}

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
  for (const ConditionGroup& part : p.parts) {
    const auto square = balanced_latin_square(int(part.lightings.size()));
    const std::vector<int>& order = square[size_t(latin_row) % square.size()];
    for (int li : order) {
      std::vector<Trial> trials;
      for (int rep = 0; rep < p.repetitions; ++rep)
        for (const std::string& g : p.geometries)
          for (const std::string& t : p.textures)
            for (const std::string& a : part.areas)
              trials.push_back({0, block, rep, {g, t, part.lightings[size_t(li)], a, part.view}});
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
