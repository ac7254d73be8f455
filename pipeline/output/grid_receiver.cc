#include "pipeline/output/grid_receiver.h"

#include <algorithm>
#include <stdexcept>

#include "pipeline/output/cell_codec.h"

namespace drivable::pipeline::output {
namespace {

// Frames up to this many ids behind the newest delivered one are duplicates or late; further back means the
// sender restarted its sequence (or a very long outage), and the frame is accepted as new.
constexpr int32_t kHistory = 64;
constexpr std::size_t kMaxFragments = 65536;

}  // namespace

const char* to_string(ReceiveStatus s) noexcept {
  switch (s) {
    case ReceiveStatus::kStored: return "stored";
    case ReceiveStatus::kFrameComplete: return "frame complete";
    case ReceiveStatus::kBadDatagram: return "bad datagram";
    case ReceiveStatus::kDuplicate: return "duplicate";
    case ReceiveStatus::kLate: return "late";
    case ReceiveStatus::kTooLarge: return "frame too large";
    case ReceiveStatus::kCorrupt: return "corrupt frame (CRC)";
    case ReceiveStatus::kMalformed: return "malformed frame";
  }
  return "?";
}

GridReceiver::GridReceiver(const ReceiverOptions& options) : options_(options) {
  if (options.reassembly_slots < 1 || options.max_frame_bytes < kFrameHeaderBytes || options.max_cells == 0) {
    throw std::invalid_argument("GridReceiver: reassembly_slots >= 1, max_frame_bytes >= header, max_cells > 0");
  }
  slots_.resize(static_cast<std::size_t>(options.reassembly_slots));
  for (auto& s : slots_) {
    s.held.assign(kMaxFragments, 0);
    s.bytes.assign(options.max_frame_bytes, 0);
  }
  cls_.assign(options.max_cells, 0);
  height_.assign(options.max_cells, 0.0f);
  confidence_.assign(options.max_cells, 0.0f);
}

bool GridReceiver::already_delivered(uint32_t frame_id) const noexcept {
  if (!delivered_any_) return false;
  const auto d = static_cast<int32_t>(newest_delivered_ - frame_id);
  return d >= 0 && d < kHistory;
}

GridReceiver::Slot* GridReceiver::slot_for(uint32_t frame_id) noexcept {
  Slot* free_slot = nullptr;
  Slot* oldest = nullptr;
  int32_t oldest_age = 0;
  for (auto& s : slots_) {
    if (s.used && s.frame_id == frame_id) return &s;
    if (!s.used) {
      if (free_slot == nullptr) free_slot = &s;
      continue;
    }
    const auto age = static_cast<int32_t>(frame_id - s.frame_id);  // > 0: the slot's frame is older
    if (oldest == nullptr || age > oldest_age) {
      oldest = &s;
      oldest_age = age;
    }
  }
  if (free_slot != nullptr) return free_slot;
  if (oldest == nullptr || oldest_age <= 0) return nullptr;
  ++counters_.frames_incomplete;
  oldest->used = false;
  return oldest;
}

ReceiveStatus GridReceiver::accept(std::span<const uint8_t> datagram, int64_t receive_ns) noexcept {
  ++counters_.datagrams;
  counters_.bytes += datagram.size();
  const auto h = parse_datagram_header(datagram);
  if (!h) {
    ++counters_.bad_datagrams;
    return ReceiveStatus::kBadDatagram;
  }
  if (h->frame_bytes > options_.max_frame_bytes) {
    ++counters_.frames_too_large;
    return ReceiveStatus::kTooLarge;
  }
  if (already_delivered(h->frame_id)) {
    const auto d = static_cast<int32_t>(newest_delivered_ - h->frame_id);
    if ((recent_mask_ >> d) & 1u) {
      ++counters_.duplicate_datagrams;
      return ReceiveStatus::kDuplicate;
    }
    ++counters_.late_datagrams;
    return ReceiveStatus::kLate;
  }
  Slot* slot = slot_for(h->frame_id);
  if (slot == nullptr) {
    ++counters_.late_datagrams;
    return ReceiveStatus::kLate;
  }
  if (!slot->used) {
    slot->used = true;
    slot->frame_id = h->frame_id;
    slot->frame_bytes = h->frame_bytes;
    slot->fragment_count = h->fragment_count;
    slot->fragments_held = 0;
    slot->payload_bytes = 0;
    slot->datagram_bytes = 0;
    slot->first_receive_ns = receive_ns;
    std::fill_n(slot->held.begin(), h->fragment_count, uint8_t{0});
  } else if (slot->frame_bytes != h->frame_bytes || slot->fragment_count != h->fragment_count) {
    ++counters_.bad_datagrams;
    return ReceiveStatus::kBadDatagram;
  }
  if (slot->held[h->fragment_index] != 0) {
    ++counters_.duplicate_datagrams;
    return ReceiveStatus::kDuplicate;
  }
  const auto payload = datagram.subspan(h->header_bytes);
  std::copy(payload.begin(), payload.end(), slot->bytes.begin() + h->offset);
  slot->held[h->fragment_index] = 1;
  ++slot->fragments_held;
  slot->payload_bytes += payload.size();
  slot->datagram_bytes += datagram.size();
  slot->last_receive_ns = receive_ns;
  if (slot->fragments_held < slot->fragment_count) return ReceiveStatus::kStored;
  return complete(*slot);
}

ReceiveStatus GridReceiver::complete(Slot& slot) noexcept {
  slot.used = false;
  const std::span<const uint8_t> bytes(slot.bytes.data(), slot.frame_bytes);
  // Overlapping fragments can hold every index and still leave a hole; the CRC would catch it, this names it.
  if (slot.payload_bytes != slot.frame_bytes || le::get_u32(bytes.data() + kCrcOffset) != frame_crc(bytes)) {
    ++counters_.frames_corrupt;
    return ReceiveStatus::kCorrupt;
  }
  const auto h = parse_frame_header(bytes);
  if (!h || h->cells() == 0 || h->cells() > options_.max_cells) {
    ++counters_.frames_malformed;
    return ReceiveStatus::kMalformed;
  }
  const std::size_t cells = h->cells();
  const auto cls = std::span<uint8_t>(cls_.data(), cells);
  const auto class_section = bytes.subspan(h->header_bytes, h->class_bytes);
  bool ok = h->encoding == CellEncoding::kRun ? decode_classes_run(class_section, h->cols, cls)
                                               : decode_classes_packed2(class_section, cls);
  std::span<const float> height;
  std::span<const float> confidence;
  std::size_t pos = h->header_bytes + std::size_t{h->class_bytes};
  if (ok && (h->layers & kLayerHeight) != 0) {
    const auto out = std::span<float>(height_.data(), cells);
    ok = decode_heights(bytes.subspan(pos, h->height_bytes), cls, out);
    height = out;
  }
  pos += h->height_bytes;
  if (ok && (h->layers & kLayerConfidence) != 0) {
    const auto out = std::span<float>(confidence_.data(), cells);
    ok = decode_confidence(bytes.subspan(pos, h->confidence_bytes), cls, out);
    confidence = out;
  }
  if (!ok) {
    ++counters_.frames_malformed;
    return ReceiveStatus::kMalformed;
  }

  // Delivered: frames older than this one can no longer be delivered in order, so their slots are released.
  for (auto& s : slots_) {
    if (s.used && static_cast<int32_t>(slot.frame_id - s.frame_id) > 0) {
      s.used = false;
      ++counters_.frames_incomplete;
    }
  }
  if (!delivered_any_) {
    recent_mask_ = 1;
  } else {
    const auto d = static_cast<int32_t>(slot.frame_id - newest_delivered_);
    recent_mask_ = (d <= 0 || d >= kHistory) ? 1u : (recent_mask_ << d) | 1u;
  }
  // Frames are only ever delivered newer than the newest so far (already_delivered() rejects the rest), or far
  // enough back to count as a sender restart.
  delivered_any_ = true;
  newest_delivered_ = slot.frame_id;
  ++counters_.frames;

  frame_.header = *h;
  frame_.cls = cls;
  frame_.height_m = height;
  frame_.confidence = confidence;
  frame_.fragments = slot.fragment_count;
  frame_.datagram_bytes = slot.datagram_bytes;
  frame_.first_receive_ns = slot.first_receive_ns;
  frame_.last_receive_ns = slot.last_receive_ns;
  return ReceiveStatus::kFrameComplete;
}

void GridReceiver::flush() noexcept {
  for (auto& s : slots_) {
    if (s.used) {
      s.used = false;
      ++counters_.frames_incomplete;
    }
  }
}

}  // namespace drivable::pipeline::output
