// The capture options drivable-sim uses for a scene when no command-line override is given: the scene's mount,
// spin rate, seed and noise settings. Shared with the accuracy tests so a test renders exactly what
// `drivable-sim --scene S --sensor M --frames N` renders (and what tools/score-library scores).
#pragma once

#include <string>

#include "tools/simcore/capture.h"
#include "tools/simcore/scene.h"

namespace drivable::sim {

inline CaptureOptions scene_capture_options(const Scene& scene, int frames, const std::string& out_dir,
                                            const std::string& scene_file) {
  CaptureOptions o;
  o.frames = frames;
  o.out_dir = out_dir;
  o.scene_file = scene_file;
  o.sweep.rpm = scene.sensor.rpm;
  o.sweep.mount = mount_pose(scene.sensor);
  o.sweep.range_sigma_m = scene.sensor.range_sigma_m;
  o.sweep.dropout = scene.sensor.dropout;
  o.sweep.spurious_rate = scene.sensor.spurious_rate;
  o.sweep.seed = scene.sensor.seed;
  return o;
}

}  // namespace drivable::sim
