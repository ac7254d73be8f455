// drivable-sim: renders a scene file into a capture with ground truth (docs/simulator.md).
//   drivable-sim --scene test/scenes/urban-curbs.yaml --sensor vlp16 --frames 5 --out /tmp/urban
//   drivable-sim ... --kitti-out /tmp/urban-kitti   (also SemanticKITTI-format frames, tools/simcore/kitti_writer.h)
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/registry/registry.h"
#include "tools/sim/scene_capture.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/kitti_writer.h"
#include "tools/simcore/scene_yaml.h"

namespace {

// "x,y,z,roll,pitch,yaw" in metres and degrees.
bool parse_mount(const std::string& text, drivable::sim::Pose6& out) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      v.push_back(std::stod(item));
    } catch (const std::exception&) {
      return false;
    }
  }
  if (v.size() != 6) return false;
  const double k = std::numbers::pi / 180.0;
  out = {v[0], v[1], v[2], v[3] * k, v[4] * k, v[5] * k};
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  namespace sim = drivable::sim;
  namespace drivers = drivable::drivers;
  CLI::App app{"Render a scene into a LiDAR capture with ground truth (docs/simulator.md)"};
  std::string scene_path, sensor, out_dir, mount_text, calibration_path, kitti_dir;
  int frames = 5;
  double rpm = 0.0;
  long long seed = -1;
  bool no_grid = false;
  app.add_option("--scene", scene_path, "Scene file (YAML)")->required();
  app.add_option("--sensor", sensor, "Model identifier, e.g. vlp16, hdl64e-s2, rs-helios, c32-v4")->required();
  app.add_option("--frames", frames, "Rotations to render")->check(CLI::Range(1, 10000));
  app.add_option("--out", out_dir, "Output folder (created)")->required();
  app.add_option("--mount", mount_text, "Sensor pose on the vehicle: x,y,z,roll,pitch,yaw (m, deg); default: scene");
  app.add_option("--rpm", rpm, "Spin rate; default: scene (600)")->check(CLI::Range(300.0, 1200.0));
  app.add_option("--seed", seed, "Noise seed; default: scene");
  app.add_option("--calibration", calibration_path, "Calibration file of the unit; default: nominal table");
  app.add_flag("--no-grid", no_grid, "Skip the truth grids (faster)");
  app.add_option("--kitti-out", kitti_dir,
                 "Also write the rotations as SemanticKITTI frames here (velodyne/, labels/, poses.txt, calib.txt)");
  CLI11_PARSE(app, argc, argv);

  const sim::SceneResult parsed = sim::load_scene_file(scene_path);
  if (!parsed.ok()) {
    for (const auto& e : parsed.errors) fmt::print(stderr, "{}\n", e.to_string());
    return 2;
  }
  const drivers::SensorModel* model = drivers::find_model(sensor);
  if (model == nullptr) {
    fmt::print(stderr, "unknown sensor model '{}'; known:", sensor);
    for (const auto* m : drivers::all_models()) fmt::print(stderr, " {}", m->id);
    fmt::print(stderr, "\n");
    return 2;
  }
  const drivers::CalibrationResult cal = drivers::load_calibration(*model, calibration_path);
  if (!cal.ok()) {
    fmt::print(stderr, "{}\n", cal.error);
    return 2;
  }
  const sim::Scene& scene = parsed.scene;
  sim::CaptureOptions o = sim::scene_capture_options(scene, frames, out_dir, scene_path);
  o.truth_grid = !no_grid;
  if (rpm > 0) o.sweep.rpm = rpm;
  if (seed >= 0) o.sweep.seed = static_cast<uint64_t>(seed);
  if (!mount_text.empty() && !parse_mount(mount_text, o.sweep.mount)) {
    fmt::print(stderr, "--mount: expected x,y,z,roll,pitch,yaw (metres, degrees)\n");
    return 2;
  }
  try {
    const sim::World world(scene);
    auto encoder = drivers::make_encoder(*model, cal.calibration, false);
    if (!encoder) {
      fmt::print(stderr, "no packet encoder for model '{}'\n", sensor);
      return 2;
    }
    const sim::CaptureSummary s = sim::write_capture(world, *model, cal.calibration, *encoder, o);
    fmt::print("{}: {} frames of {} -> {} ({} data + {} aux packets, {} points); {:.3f} s per frame rendering, "
               "{:.3f} s per frame truth grid\n",
               scene.name, s.frames, model->id, out_dir, s.data_packets, s.aux_packets, s.points,
               s.render_seconds / s.frames, s.grid_seconds / s.frames);
    if (!kitti_dir.empty()) {
      const sim::KittiExportSummary k = sim::write_kitti_frames(world, *model, cal.calibration, o.sweep, out_dir, kitti_dir);
      fmt::print("{}: {} SemanticKITTI frames ({} points) -> {}\n", scene.name, k.frames, k.points, kitti_dir);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "drivable-sim: {}\n", e.what());
    return 1;
  }
  return 0;
}
