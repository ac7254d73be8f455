// Fingerprints of a frame's perception outputs, to check that two ways of running the chain compute the same thing
// bit for bit (FNV-1a over the bytes of every buffer, per buffer so a mismatch names the buffer).
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "pipeline/stages/stage.h"

namespace drivable::test {

template <typename T>
uint64_t fnv1a(const std::vector<T>& v) {
  uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(T); ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

// Buffer name -> hash, over every per-pixel and per-cell buffer of PerceptionBuffers and the output grid.
inline std::map<std::string, uint64_t> perception_hashes(const pipeline::Frame& f) {
  const auto& b = f.perception;
  std::map<std::string, uint64_t> h;
  h["level_x"] = fnv1a(b.level_x);
  h["level_y"] = fnv1a(b.level_y);
  h["level_z"] = fnv1a(b.level_z);
  h["skewed_x"] = fnv1a(b.skewed_x);
  h["skewed_y"] = fnv1a(b.skewed_y);
  h["skewed_z"] = fnv1a(b.skewed_z);
  h["pixel_cell"] = fnv1a(b.pixel_cell);
  h["point_label"] = fnv1a(b.point_label);
  h["road_pixel"] = fnv1a(b.road_pixel);
  h["cell_min_z"] = fnv1a(b.cell_min_z);
  h["cell_max_z"] = fnv1a(b.cell_max_z);
  h["cell_points"] = fnv1a(b.cell_points);
  h["cell_state"] = fnv1a(b.cell_state);
  h["ground_g"] = fnv1a(b.ground_g);
  h["cell_ground_points"] = fnv1a(b.cell_ground_points);
  h["cell_obstacle_points"] = fnv1a(b.cell_obstacle_points);
  h["obstacle_cell"] = fnv1a(b.obstacle_cell);
  h["step_cell"] = fnv1a(b.step_cell);
  h["road_area"] = fnv1a(b.road_area);
  h["reach_mask"] = fnv1a(b.reach_mask);
  h["reachable"] = fnv1a(b.reachable);
  h["previous_moved"] = fnv1a(b.previous_moved);
  h["drivable"] = fnv1a(b.drivable);
  h["drivable_probability"] = fnv1a(b.drivable_probability);
  h["grid.cls"] = fnv1a(f.grid.cls);
  h["grid.height_m"] = fnv1a(f.grid.height_m);
  h["grid.confidence"] = fnv1a(f.grid.confidence);
  return h;
}

}  // namespace drivable::test
