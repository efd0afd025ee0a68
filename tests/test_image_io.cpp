// Image files as Lucent reads and writes them: what a header declares is checked before
// OpenImageIO or OpenEXR allocate for it, and written images read back as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io/image_io.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;

Image gradient(int w, int h, int c) {
  Image im(w, h, c);
  for (size_t i = 0; i < im.pixels.size(); ++i) im.pixels[i] = float(i % 97) / 96.0f;
  return im;
}

// The offset of the 4-byte size of the EXR header attribute `name` (after its name and type).
size_t exr_attribute_size_at(const std::string& bytes, const std::string& name) {
  const size_t at = bytes.find(std::string(name) + '\0', 8);
  if (at == std::string::npos) return 0;
  const size_t type_end = bytes.find('\0', at + name.size() + 1);
  return type_end + 1;
}

void put_u32(std::string& bytes, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) bytes[at + size_t(k)] = char((v >> (8 * k)) & 0xff);
}
uint32_t get_u32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= uint32_t(uint8_t(bytes[at + size_t(k)])) << (8 * k);
  return v;
}

TEST(ImageIo, WrittenImagesReadBackAtTheirPrecision) {
  // 8-bit PNG to 1/255, 16-bit PNG to 1/65535, float EXR exactly; every row in its place (the
  // reader goes a row at a time).
  TempDir dir;
  const Image im = gradient(37, 23, 3);
  const struct {
    const char* name;
    PixelFormat format;
    float tolerance;
  } cases[] = {{"a.png", PixelFormat::UInt8, 0.5f / 255}, {"b.png", PixelFormat::UInt16, 0.5f / 65535},
               {"c.exr", PixelFormat::Float32, 0.0f}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    ASSERT_TRUE(write_image(dir / c.name, im, c.format).ok());
    Result<Image> back = read_image(dir / c.name);
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_EQ(back->width, im.width);
    ASSERT_EQ(back->height, im.height);
    ASSERT_EQ(back->channels, im.channels);
    float worst = 0;
    for (size_t i = 0; i < im.pixels.size(); ++i) worst = std::max(worst, std::abs(back->pixels[i] - im.pixels[i]));
    EXPECT_LE(worst, c.tolerance + 1e-7f);
  }
  // Nothing but the three files: no partial file left beside them.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 3u);
}

TEST(ImageIo, HeadersDeclaringMoreThanLucentReadsAreRefusedBeforeAllocation) {
  TempDir dir;
  ASSERT_TRUE(write_image(dir / "ok.exr", gradient(64, 32, 3), PixelFormat::Float32).ok());
  const std::string good = test::read_file(dir / "ok.exr");
  // The caller's cap on values: 64 x 32 x 3 = 6144 values, refused under a cap of 6000, read at 6144.
  Result<Image> capped = read_image(dir / "ok.exr", 6000);
  ASSERT_FALSE(capped.ok());
  EXPECT_NE(capped.error().message.find("64 x 32 pixels of 3 channels"), std::string::npos) << capped.error().message;
  EXPECT_TRUE(read_image(dir / "ok.exr", 6144).ok());

  // An attribute whose size runs past the end of the file (OpenEXR would allocate it first).
  const size_t comp = exr_attribute_size_at(good, "compression");
  ASSERT_GT(comp, 0u);
  std::string huge = good;
  put_u32(huge, comp, 0x7fffff00u);
  test::write_file(dir / "huge.exr", huge);
  Result<Image> r = read_image(dir / "huge.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("declares 2147483392 bytes"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("huge.exr"), std::string::npos) << r.error().message;

  // A data window wider than 65536 pixels: refused by Lucent's walk of the header, before
  // OpenEXR sizes its line buffers from it.
  const size_t dw = exr_attribute_size_at(good, "dataWindow");
  ASSERT_GT(dw, 0u);
  ASSERT_EQ(get_u32(good, dw), 16u);
  std::string wide = good;
  put_u32(wide, dw + 4 + 8, 99999);  // xMax
  test::write_file(dir / "wide.exr", wide);
  r = read_image(dir / "wide.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("100000 x 32 pixels of 3 channels"), std::string::npos) << r.error().message;

  // A fixed-size attribute declared at another size (OpenEXR reads a v2f's 8 bytes whatever it
  // declares, and would read on from there).
  const size_t centre = exr_attribute_size_at(good, "screenWindowCenter");
  ASSERT_GT(centre, 0u);
  ASSERT_EQ(get_u32(good, centre), 8u);
  std::string v2f = good;
  put_u32(v2f, centre, 44);
  test::write_file(dir / "v2f.exr", v2f);
  r = read_image(dir / "v2f.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'screenWindowCenter' of type v2f declares 44 bytes; a v2f holds 8"), std::string::npos)
      << r.error().message;

  // A channel list whose declared size is not what its channels take: OpenEXR reads the channels
  // and would go on reading from a place other than where the declared size ends (a fuzzed file
  // then declared a 200 MB attribute there). Refused, naming the attribute.
  const size_t ch = exr_attribute_size_at(good, "channels");
  ASSERT_GT(ch, 0u);
  EXPECT_EQ(get_u32(good, ch), 3u * (2 + 16) + 1);  // "B", "G", "R": name, NUL, 16 bytes each; then NUL
  std::string shifted = good;
  put_u32(shifted, ch, get_u32(good, ch) - 16);
  test::write_file(dir / "chlist.exr", shifted);
  r = read_image(dir / "chlist.exr");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'channels' declares 39 bytes, but its chlist holds"), std::string::npos)
      << r.error().message;
}

}  // namespace
}  // namespace lucent
