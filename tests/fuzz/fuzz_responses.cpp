// The response-CSV import (`lucent session import`), against the shipped protocol.
#include <cstdlib>

#include "experiment/responses_csv.h"
#include "fuzz_support.h"

namespace {
const char* kProtocol = R"([study]
name = "fuzz"
[scale]
values = [0, 1, 2, 3, 4, 5, 6]
[stimuli]
geometries = ["bunny", "dragon"]
textures = ["none", "texture1", "texture2"]
[factors]
lighting = ["top", "back"]
area = ["whole", "local"]
view = ["fixed"]
[[parts]]
view = "fixed"
lighting = ["top", "back"]
area = ["whole", "local"]
)";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lucent;
  static const experiment::Protocol protocol = [] {
    Result<experiment::Protocol> p = experiment::parse_protocol(kProtocol, "fuzz protocol");
    if (!p.ok()) std::abort();
    return std::move(p).value();
  }();
  (void)experiment::read_responses(protocol, fuzz::input_file(data, size, ".csv"));
  return 0;
}
