// Hashing and the deterministic generator, once for the whole project: the splitmix64 finaliser
// (a 64-bit mix whose every output bit depends on every input bit), the splitmix64 generator
// built on it, and FNV-1a (64 bits) for change detection and hash tables, not for security.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace lucent {

// The golden-ratio increment of splitmix64 (and a good odd multiplier for seeding streams).
inline constexpr uint64_t kGoldenGamma = 0x9e3779b97f4a7c15ull;

inline uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// splitmix64: the project's deterministic generator (the bake's and renderers' per-sample
// streams, schedules, simulated observers).
struct SplitMix64 {
  uint64_t state;
  uint64_t next() { return mix64(state += kGoldenGamma); }
  uint64_t below(uint64_t n) {  // uniform in [0, n), without modulo bias
    if (n <= 1) return 0;
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // reject the incomplete last stripe
    uint64_t x;
    do x = next();
    while (x >= limit);
    return x % n;
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }       // [0, 1), 53 bits
  float uniform_float() { return float(next() >> 40) * 0x1.0p-24f; }  // [0, 1), 24 bits
  double normal() {  // standard normal (Box-Muller)
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
};

// FNV-1a, 64 bits, over bytes or whole words.
struct Fnv1a {
  uint64_t h = 1469598103934665603ull;
  static constexpr uint64_t kPrime = 1099511628211ull;
  Fnv1a& add(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kPrime;
    return *this;
  }
  Fnv1a& add_word(uint64_t v) {  // one step per word (hash tables of integer keys)
    h = (h ^ v) * kPrime;
    return *this;
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

inline std::string fnv1a_hex(const std::string& text) { return Fnv1a().add(text.data(), text.size()).hex(); }

}  // namespace lucent
