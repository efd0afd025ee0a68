// The protocol parser, and the schedule a parsed protocol makes (a protocol is a stranger's file:
// whatever it declares must be refused or scheduled, never crash or exhaust memory).
#include "experiment/protocol.h"
#include "experiment/schedule.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lucent::experiment;
  lucent::Result<Protocol> p = parse_protocol(std::string(reinterpret_cast<const char*>(data), size), "fuzz.toml");
  if (p.ok()) (void)make_schedule(*p, 0, 1);
  return 0;
}
