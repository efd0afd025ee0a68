// Image files through OpenImageIO; OIIO's types stay in image_io.cpp.
#pragma once

#include <filesystem>
#include <string>

#include "core/image.h"
#include "core/result.h"

namespace lucent {

enum class PixelFormat { UInt8, UInt16, Float32 };

// Writes `image` (values are written as they are; 8- and 16-bit formats clamp to [0, 1]) to a
// file whose format follows the extension (.png, .exr, .hdr, .tif, ...). Atomic: the file
// appears whole or not at all.
Status write_image(const std::filesystem::path& path, const Image& image, PixelFormat format = PixelFormat::UInt8);

// Reads any format OIIO knows, as float.
Result<Image> read_image(const std::filesystem::path& path);

// Draws `text` (ASCII) into an RGB image with its baseline's left end at (x, y), in DejaVu Sans
// (the Debian package fonts-dejavu-core) at `size` pixels. Refused when the font is missing.
Status draw_text(Image& image, int x, int y, const std::string& text, int size, float r, float g, float b);

}  // namespace lucent
