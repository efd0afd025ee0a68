// The sRGB transfer curve, once for the project (the display transform, print textures, the
// metrics' display values, texture decoding). Both ends clamp to [0, 1] and map NaN to 0.
#pragma once

#include <algorithm>
#include <cmath>

namespace lucent {

inline float srgb_encode(float linear) {
  if (!(linear > 0.0f)) return 0.0f;  // also NaN
  const float x = std::min(linear, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

inline float srgb_decode(float encoded) {
  if (!(encoded > 0.0f)) return 0.0f;  // also NaN
  const float c = std::min(encoded, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace lucent
