// The stimulus-set file parser.
#include "fuzz_support.h"
#include "study/stimulus_set.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)lucent::study::load_set(lucent::fuzz::input_file(data, size, ".toml"), std::nullopt);
  return 0;
}
