// An image file's pixels as an RGBA8 OpenGL texture, for ImGui panels (needs a current context).
#pragma once

#include "render/gl.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/image.h"
#include "textures/selection.h"

namespace lucent::cli {

// `img` box-filtered by the smallest integer factor that makes it at most `max_width` wide: a panel
// that shows a large image small uploads only what it shows (off the UI thread, before upload).
inline Image shrink_to_width(Image img, int max_width) {
  const int k = max_width > 0 ? (img.width + max_width - 1) / max_width : 1;
  if (k <= 1 || img.empty()) return img;
  return textures::downscale(img, k);
}

// Uploads `img` (gray, RGB or RGBA, values in [0, 1]) into `texture` (made when 0); returns it.
inline GLuint upload_image(const Image& img, GLuint texture) {
  std::vector<unsigned char> rgba(size_t(img.width) * size_t(img.height) * 4, 255);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int k = 0; k < 3; ++k)
        rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4 + size_t(k)] = static_cast<unsigned char>(
            std::lround(std::clamp(img.at(x, y, std::min(k, img.channels - 1)), 0.0f, 1.0f) * 255.0f));
  if (!texture) glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, img.width, img.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  return texture;
}

// The current framebuffer's pixels (read before the swap: what the next swap shows), top row first.
inline Image read_framebuffer(int width, int height) {
  std::vector<unsigned char> px(size_t(width) * size_t(height) * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  Image img(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c)
        img.at(x, height - 1 - y, c) = float(px[(size_t(y) * size_t(width) + size_t(x)) * 3 + size_t(c)]) / 255.0f;
  return img;
}

}  // namespace lucent::cli
