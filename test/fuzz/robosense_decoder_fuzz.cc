// Fuzz target for the RoboSense decoders (all six models) feeding the real ScanAssembler; the input format is
// test/support/decoder_fuzz.h's (bit 7 of the selector sends a record to the DIFOP path).
#include <cstddef>
#include <cstdint>

#include "drivers/robosense/robosense.h"
#include "test/support/decoder_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace drivable::drivers;
  static test_support::DecoderFuzzer fuzzer(robosense_models(), make_robosense_decoder);
  fuzzer.run(data, size);
  return 0;
}
