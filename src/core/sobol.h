// Owen-scrambled Sobol points, once for the project (the AO bake's directions, the path
// tracer's pixel positions): the first two dimensions of the Sobol sequence, a (0, 2)-sequence,
// so that every power-of-two run of samples is stratified in every elementary interval, with
// Burley's hash-based Owen scrambling ("Practical hash-based Owen scrambling", JCGT 2020), which
// keeps that stratification and makes the points of different seeds independent.
#pragma once

#include <cstdint>

namespace lucent {

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

// The second dimension of the Sobol sequence (the first is the bit-reversed index), linear in
// the index over GF(2): sobol2(a ^ b) = sobol2(a) ^ sobol2(b).
inline uint32_t sobol2(uint32_t i) {
  uint32_t r = 0;
  for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
    if (i & 1) r ^= v;
  return r;
}

// Owen scrambling of a bit-reversed value: a hash in which each bit depends only on the bits
// below it, so that on the reversed value it flips every bit depending on the bits above it.
inline uint32_t owen_of_reversed(uint32_t x, uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return reverse_bits(x);
}

// 32 scrambled bits as a float in (0, 1).
inline float unit_from_bits(uint32_t x) { return (float(int32_t(x >> 8)) + 0.5f) * 0x1p-24f; }

// Point `index` of the two-dimensional Owen-scrambled Sobol sequence of seeds (seed1, seed2),
// in (0, 1)^2.
inline void owen_sobol_2d(uint32_t index, uint32_t seed1, uint32_t seed2, float& u, float& v) {
  u = unit_from_bits(owen_of_reversed(index, seed1));  // dimension 1 reversed is the index itself
  v = unit_from_bits(owen_of_reversed(reverse_bits(sobol2(index)), seed2));
}

}  // namespace lucent
