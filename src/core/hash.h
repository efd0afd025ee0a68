// The splitmix64 finaliser: a 64-bit hash whose every output bit depends on every input bit. The
// bake and the selection renderer hash (seed, texel or pixel) with it into per-sample seeds.
#pragma once

#include <cstdint>

namespace lucent {

inline uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace lucent
