// An image file's pixels as an RGBA8 OpenGL texture, for ImGui panels (needs a current context).
#pragma once

#include "render/gl.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/image.h"

namespace lucent::cli {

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

}  // namespace lucent::cli
