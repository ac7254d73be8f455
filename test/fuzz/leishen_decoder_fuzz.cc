// Fuzz target for the Leishen decoders (all five models) feeding the real ScanAssembler; the input format is
// test/support/decoder_fuzz.h's (bit 7 of the selector sends a record to the DIFOP path, port 2369).
#include <cstddef>
#include <cstdint>

#include "drivers/leishen/leishen.h"
#include "test/support/decoder_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace drivable::drivers;
  static test_support::DecoderFuzzer fuzzer(leishen_models(), make_leishen_decoder);
  fuzzer.run(data, size);
  return 0;
}
