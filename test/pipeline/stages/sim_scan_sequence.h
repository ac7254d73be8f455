// A simulated drive as the perception chain sees it: a scene of test/scenes/ rendered in-process exactly as
// `drivable-sim --scene S --sensor M --frames N` renders it (tools/sim/scene_capture.h), decoded through the normal
// drivers, and kept as a list of scans with the poses `drivable-eval --sim` gives them (frame pose and the motion
// samples of the rotation, so the deskew stage works). For benchmarks and tests on realistic frames; setup code
// (allocates, throws on errors).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/loader.h"
#include "drivers/registry/registry.h"
#include "pipeline/stages/stage.h"
#include "test/support/test_paths.h"
#include "tools/sim/scene_capture.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/evaluate.h"
#include "tools/simcore/scene_yaml.h"

namespace drivable::test {

// One decoded rotation and what the replay attaches to it.
struct RecordedScan {
  drivers::Scan scan;
  pipeline::EgoPose pose;
  pipeline::MotionSamples motion;
  bool scored = false;  // one of the rendered rotations (not the lead-in / lead-out part scan)
};

struct SimScanSequence {
  config::Config config;  // as drivable-eval --sim configures it (default for the model, the scene's mount)
  drivers::ImageGeometry geometry;
  std::vector<RecordedScan> scans;  // in publish order

  // Copies scan `k` into `frame` (allocated with `geometry`; no allocation then) with its pose and motion.
  void load(std::size_t k, pipeline::Frame& frame) const {
    frame.scan = scans[k].scan;
    frame.pose = scans[k].pose;
    frame.motion = scans[k].motion;
  }
};

// Renders `frames` rotations of `scene` (a name of test/scenes/) for `model_id` into a temporary folder, decodes
// them and removes the folder. estimate_mount: no mounting pose configured, the scans stay in the sensor frame
// (drivable-eval --estimate-mount).
inline SimScanSequence render_scan_sequence(const std::string& scene, const std::string& model_id, int frames,
                                            bool estimate_mount = false) {
  namespace fs = std::filesystem;
  const fs::path scene_path = source_dir() / "test" / "scenes" / (scene + ".yaml");
  const sim::SceneResult parsed = sim::load_scene_file(scene_path.string());
  if (!parsed.ok()) throw std::runtime_error(parsed.errors[0].to_string());
  const drivers::SensorModel* model = drivers::find_model(model_id);
  if (model == nullptr) throw std::runtime_error("unknown model " + model_id);
  // The process id keeps parallel runs out of each other's folders.
  const fs::path dir =
      fs::temp_directory_path() / ("drivable_scans_" + scene + "_" + model_id + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    const sim::World world(parsed.scene);
    sim::CaptureOptions o = sim::scene_capture_options(parsed.scene, frames, dir.string(), scene_path.string());
    o.truth_grid = false;  // the chain does not read the truth
    auto encoder = drivers::make_encoder(*model, model->nominal, false);
    if (!encoder) throw std::runtime_error("no encoder for " + model_id);
    sim::write_capture(world, *model, model->nominal, *encoder, o);
  }

  SimScanSequence seq;
  seq.config = config::default_config_for_sensor(model_id, "");
  seq.config.sensors[0].rpm = parsed.scene.sensor.rpm;
  if (!estimate_mount) {
    const sim::Pose6 m = sim::mount_pose(parsed.scene.sensor);
    const double k = 180.0 / std::numbers::pi;
    seq.config.sensors[0].mount = config::Pose{m.x, m.y, m.z, m.roll * k, m.pitch * k, m.yaw * k};
  }
  std::vector<sim::PoseRow> poses;
  std::string err;
  if (!sim::read_poses_csv((dir / "poses.csv").string(), poses, err)) throw std::runtime_error(err);
  std::vector<int64_t> starts;
  for (const auto& p : poses) starts.push_back(p.time_ns);

  seq.geometry = drivers::make_geometry(model->nominal, model->columns_at(seq.config.sensors[0].rpm), 1);
  std::vector<pipeline::Frame> pool(4);
  for (auto& f : pool) f.allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
  sim::ReplayOptions ro;
  ro.rpm = seq.config.sensors[0].rpm;
  if (seq.config.sensors[0].mount) ro.sensor_to_vehicle = sim::pose_matrix(*seq.config.sensors[0].mount);
  const sim::ReplayStats st = sim::replay_capture(
      (dir / "capture.pcap").string(), *model, model->nominal, seq.geometry, ro, pool, [&](pipeline::Frame& f) {
        RecordedScan r;
        r.scan = f.scan;
        const int k = sim::frame_of_scan(f.scan, starts);
        if (k >= 0) {
          r.pose = sim::interpolate(poses, f.scan.start_time_ns);
          pipeline::sample_motion([&](int64_t t) { return sim::interpolate(poses, t); }, f.scan.start_time_ns,
                                  f.scan.end_time_ns, r.motion);
        }
        r.scored = k >= 0 && f.scan.complete;
        seq.scans.push_back(std::move(r));
      });
  fs::remove_all(dir);
  if (!st.error.empty()) throw std::runtime_error(st.error);
  return seq;
}

}  // namespace drivable::test
