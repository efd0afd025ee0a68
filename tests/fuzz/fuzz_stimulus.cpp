// The stimulus-file parser; what it accepts must write back (stimulus_to_toml) to a file it
// accepts again with the same text.
#include <cstdlib>

#include "fuzz_support.h"
#include "render/stimulus_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lucent;
  Result<StimulusSpec> s = load_stimulus(fuzz::input_file(data, size, ".toml"));
  if (!s.ok()) return 0;
  const std::string once = stimulus_to_toml(*s);
  Result<StimulusSpec> again = load_stimulus(fuzz::input_file(reinterpret_cast<const uint8_t*>(once.data()), once.size(), ".toml"));
  if (!again.ok() || stimulus_to_toml(*again) != once) std::abort();  // the round trip is a promise
  return 0;
}
