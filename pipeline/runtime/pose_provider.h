// Where a frame's EgoPose comes from: a poses.csv beside the capture in replay, UDP pose messages live
// (docs/pose-protocol.md), or nothing (invalid pose: the stages assume the vehicle is still; status says so).
// pose_at() and poll() run on the ingest thread's hot path: no allocation, no exceptions; construction may throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pipeline/stages/stage.h"

namespace drivable::pipeline::runtime {

enum class PoseSource : uint8_t { kNone, kCsv, kUdp };
const char* to_string(PoseSource s) noexcept;

// Poses further than this from the nearest sample (before the first, after the last, or across a gap) are invalid:
// the provider interpolates but never extrapolates.
inline constexpr int64_t kMaxPoseGapNs = 500'000'000;

// Linear in position, shortest-way in each angle; `t` clamped to [a.time_ns, b.time_ns].
[[nodiscard]] EgoPose interpolate_pose(const EgoPose& a, const EgoPose& b, int64_t t) noexcept;
// The pose at `t` from samples sorted by time; invalid when `t` is more than kMaxPoseGapNs from usable samples.
[[nodiscard]] EgoPose pose_from_track(std::span<const EgoPose> sorted, int64_t t) noexcept;

struct PoseCounters {
  uint64_t samples = 0;        // poses loaded or received
  uint64_t rejected = 0;       // malformed messages, or times running backwards
  uint64_t lookups = 0;
  uint64_t invalid_lookups = 0;  // scan time outside the covered span
};

class PoseProvider {
 public:
  virtual ~PoseProvider() = default;
  [[nodiscard]] virtual EgoPose pose_at(int64_t time_ns) noexcept = 0;
  // Live providers take what their socket holds, without blocking.
  virtual void poll() noexcept {}
  [[nodiscard]] virtual PoseSource source() const noexcept = 0;
  [[nodiscard]] virtual PoseCounters counters() const noexcept = 0;
};

class NoPoseProvider final : public PoseProvider {
 public:
  EgoPose pose_at(int64_t time_ns) noexcept override;
  [[nodiscard]] PoseSource source() const noexcept override { return PoseSource::kNone; }
  [[nodiscard]] PoseCounters counters() const noexcept override { return counters_; }

 private:
  PoseCounters counters_;
};

// poses.csv: one pose per line, `time_ns,x,y,z,roll,pitch,yaw` (ns since epoch in the capture's clock; metres and
// radians, odometry frame, x forward, y left, z up); an optional header line; '#' comments.
class CsvPoseProvider final : public PoseProvider {
 public:
  // Throws std::runtime_error naming the file and line of the first problem.
  explicit CsvPoseProvider(const std::string& path);
  EgoPose pose_at(int64_t time_ns) noexcept override;
  [[nodiscard]] PoseSource source() const noexcept override { return PoseSource::kCsv; }
  [[nodiscard]] PoseCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::size_t size() const noexcept { return poses_.size(); }

 private:
  std::vector<EgoPose> poses_;
  PoseCounters counters_;
};

// docs/pose-protocol.md: 64-byte datagrams "DRVP", version 1.
inline constexpr std::size_t kPoseMessageBytes = 64;
inline constexpr uint32_t kPoseMagic = 0x50565244u;  // bytes "DRVP"
void write_pose_message(const EgoPose& pose, uint8_t* out) noexcept;
[[nodiscard]] bool parse_pose_message(std::span<const uint8_t> bytes, EgoPose& out) noexcept;

class UdpPoseProvider final : public PoseProvider {
 public:
  // Binds `bind_address:port` (port 0 = ephemeral, see local_port()). Throws on socket errors.
  UdpPoseProvider(const std::string& bind_address, uint16_t port, std::size_t history = 256);
  ~UdpPoseProvider() override;
  EgoPose pose_at(int64_t time_ns) noexcept override;
  void poll() noexcept override;
  [[nodiscard]] PoseSource source() const noexcept override { return PoseSource::kUdp; }
  [[nodiscard]] PoseCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] uint16_t local_port() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PoseCounters counters_;
};

// The provider for a replay of `pcap_path`: a poses.csv in the same folder, or none.
std::unique_ptr<PoseProvider> make_replay_pose_provider(const std::string& pcap_path);

}  // namespace drivable::pipeline::runtime
