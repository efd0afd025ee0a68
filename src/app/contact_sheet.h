// Tiles of images side by side, shared by the commands that show an approximation beside its
// reference (bench translucency's sheet, lucent compare).
#pragma once

#include <cmath>

#include "core/image.h"
#include "render/stimulus_renderer.h"

namespace lucent::cli {

// The image at its best scale s through the display transform at the reference's exposure.
inline Image scaled_display(const Image& rgba, double s, float exposure_stops) {
  return display_rgb(rgba, exposure_stops + float(std::log2(s > 0.0 ? s : 1.0)));
}

// Copies an RGB tile into the sheet with its top-left corner at (x0, y0); the tile must fit.
inline void paste(Image& sheet, const Image& tile, int x0, int y0) {
  for (int y = 0; y < tile.height; ++y)
    for (int x = 0; x < tile.width; ++x)
      for (int c = 0; c < 3; ++c) sheet.at(x0 + x, y0 + y, c) = tile.at(x, y, c);
}

}  // namespace lucent::cli
