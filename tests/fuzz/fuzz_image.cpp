// The image readers as Lucent uses them: PNG textures, and HDR/EXR maps made into an environment.
// The first byte picks the format, the rest is the file. Headers may declare at most 2^12 values
// here (Lucent's own limit is 2^30): a fuzzed header that declares a large image within the limit
// is valid, and allocating it (and making an environment of it) each time would spend the run on
// work whose path does not depend on the size instead of on parsing.
#include "fuzz_support.h"
#include "io/image_io.h"
#include "render/environment.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kExt[] = {".png", ".hdr", ".exr"};
  int choice = 0;
  if (!lucent::fuzz::pick(data, size, 3, choice)) return 0;
  lucent::Result<lucent::Image> img = lucent::read_image(lucent::fuzz::input_file(data, size, kExt[choice]), uint64_t(1) << 12);
  if (img.ok() && choice > 0) (void)lucent::make_environment(*img, "fuzz");
  return 0;
}
