// drivable-eval: scores the drivable-area pipeline against truth (docs/evaluation.md).
//   drivable-eval --sim /tmp/urban --json urban.json
//   drivable-eval --kitti-bin 000000.bin 000001.bin --kitti-label 000000.label 000001.label --sensor hdl64e-s2
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <exception>
#include <fstream>
#include <string>

#include "tools/eval/diff_png.h"
#include "tools/eval/miss_breakdown.h"
#include "tools/simcore/evaluate.h"

int main(int argc, char** argv) {
  namespace sim = drivable::sim;
  CLI::App app{"Score the drivable-area pipeline against truth (docs/evaluation.md)"};
  sim::EvalOptions o;
  app.add_option("--sim", o.sim_dir, "Simulator output folder (drivable-sim --out)");
  app.add_option("--kitti-bin", o.kitti_bins, "SemanticKITTI .bin scans, in order");
  app.add_option("--kitti-label", o.kitti_labels, "SemanticKITTI .label files, one per scan");
  app.add_option("--sensor", o.sensor, "Model of the KITTI scans, e.g. hdl64e-s2");
  app.add_option("--mount", o.mount_text, "Sensor pose on the vehicle X,Y,Z,ROLL,PITCH,YAW (m, deg); KITTI input");
  app.add_option("--poses", o.poses_path, "KITTI odometry poses (3x4 per line) for the fusion over time");
  app.add_option("--kitti-calib", o.kitti_calib, "KITTI calib.txt: convert camera poses with its Tr");
  app.add_option("--config", o.config_path, "Daemon configuration file; default: defaults for the model");
  app.add_option("--json", o.json_path, "Write the report as JSON here");
  app.add_flag("--vegetation-nonground", o.vegetation_nonground,
               "Count vegetation (KITTI 70, simulated grass) as non-ground instead of leaving it out");
  app.add_flag("--estimate-mount", o.estimate_mount, "--sim: do not configure the simulated mount");
  app.add_option("--max-frames", o.max_frames, "Score at most this many frames");
  app.add_option("--lanes", o.lanes,
                 "2: run the reachable stage beside road on a second thread, as the daemon does; 1: every stage in "
                 "order on one thread (docs/runtime.md, Lanes)")
      ->check(CLI::Range(1, 2))
      ->capture_default_str();
  std::string diff_dir;
  app.add_option("--diff-dir", diff_dir, "--sim: write diff_NNNNNN.png (truth vs output) and layers_NNNNNN.png (M1, M2, M3) per scored frame here");
  bool misses = false;
  app.add_flag("--misses", misses, "--sim: also print what the pipeline's layers said where drivable cells were missed");
  CLI11_PARSE(app, argc, argv);
  drivable::tools::MissBreakdown breakdown;
  if (!diff_dir.empty() || misses) {
    o.on_grid = [&](int frame, const sim::TruthGrid& truth, const drivable::pipeline::Frame& out) {
      if (misses) breakdown.add(truth, out);
      if (diff_dir.empty()) return;
      std::string err = drivable::tools::write_diff_png(truth, out.grid, fmt::format("{}/diff_{:06d}.png", diff_dir, frame), 2);
      if (err.empty())
        err = drivable::tools::write_layers_png(truth, out.perception, fmt::format("{}/layers_{:06d}.png", diff_dir, frame), 2);
      if (!err.empty()) throw std::runtime_error(err);
    };
  }
  if (o.sim_dir.empty() == o.kitti_bins.empty()) {
    fmt::print(stderr, "drivable-eval: give either --sim DIR or --kitti-bin FILE...\n");
    return 2;
  }
  try {
    const sim::EvalReport rep = o.sim_dir.empty() ? sim::eval_kitti(o) : sim::eval_sim(o);
    fmt::print("{}", sim::to_text(rep));
    if (misses) fmt::print("{}", breakdown.to_text());
    if (!o.json_path.empty()) {
      std::ofstream out(o.json_path);
      out << sim::to_json(rep);
      if (!out) throw std::runtime_error(o.json_path + ": write failed");
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "drivable-eval: {}\n", e.what());
    return 2;
  }
  return 0;
}
