#include "drivers/common/decoder.h"

namespace drivable::drivers {

const char* to_string(PacketError e) noexcept {
  switch (e) {
    case PacketError::kNone: return "none";
    case PacketError::kTruncated: return "truncated";
    case PacketError::kBadMagic: return "bad_magic";
    case PacketError::kBadBlockFlag: return "bad_block_flag";
    case PacketError::kBadAzimuth: return "bad_azimuth";
    case PacketError::kWrongModel: return "wrong_model";
    case PacketError::kDuplicate: return "duplicate";
    case PacketError::kOutOfOrder: return "out_of_order";
    case PacketError::kCount: break;
  }
  return "unknown";
}

}  // namespace drivable::drivers
