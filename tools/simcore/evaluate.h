// The evaluation behind drivable-eval (docs/evaluation.md): runs the perception chain exactly as the daemon does
// (make_perception_stages, the daemon's configuration, and like the daemon's perception thread road and reachable
// side by side on a second lane unless EvalOptions::lanes is 1) on a simulator output folder or on
// SemanticKITTI-format frames and scores it. Header-only so the accuracy tests run the same code as the tool.
// Setup-style code: errors throw std::runtime_error with a message naming the file.
#pragma once

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/loader.h"
#include "drivers/registry/registry.h"
#include "pipeline/runtime/stage_lanes.h"
#include "pipeline/stages/deskew.h"
#include "pipeline/stages/perception.h"
#include "tools/simcore/kitti.h"
#include "tools/simcore/match.h"
#include "tools/simcore/metrics.h"
#include "tools/simcore/replay.h"

namespace drivable::sim {


struct EvalOptions {
  std::string sim_dir;
  std::vector<std::string> kitti_bins, kitti_labels;
  std::string sensor, mount_text, poses_path, kitti_calib, config_path, json_path;
  bool vegetation_nonground = false;
  bool estimate_mount = false;  // --sim: do not configure the simulated mount (the pipeline estimates it)
  int max_frames = 0;
  int lanes = 2;  // 2: reachable beside road on a second thread, as the daemon runs it (stage_lanes.h); 1: in order
  // Called for every scored frame with its truth grid and the frame after the pipeline (drivable-eval --diff-dir).
  std::function<void(int frame, const TruthGrid& truth, const pipeline::Frame& predicted)> on_grid;
};

[[noreturn]] inline void fail(const std::string& message) { throw std::runtime_error(message); }

inline std::optional<config::Pose> parse_pose(const std::string& text) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      v.push_back(std::stod(item));
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  if (v.size() != 6) return std::nullopt;
  return config::Pose{v[0], v[1], v[2], v[3], v[4], v[5]};
}

inline Eigen::Isometry3f pose_matrix(const config::Pose& p) {
  const float k = static_cast<float>(std::numbers::pi / 180.0);
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.translate(Eigen::Vector3f(static_cast<float>(p.x_m), static_cast<float>(p.y_m), static_cast<float>(p.z_m)));
  m.rotate(Eigen::AngleAxisf(static_cast<float>(p.yaw_deg) * k, Eigen::Vector3f::UnitZ()) *
           Eigen::AngleAxisf(static_cast<float>(p.pitch_deg) * k, Eigen::Vector3f::UnitY()) *
           Eigen::AngleAxisf(static_cast<float>(p.roll_deg) * k, Eigen::Vector3f::UnitX()));
  return m;
}

inline pipeline::EgoPose ego_from(const Eigen::Isometry3d& m, int64_t time_ns) {
  pipeline::EgoPose p;
  p.time_ns = time_ns;
  p.x = m.translation().x();
  p.y = m.translation().y();
  p.z = m.translation().z();
  const Eigen::Matrix3d r = m.linear();
  p.yaw = std::atan2(r(1, 0), r(0, 0));
  p.pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  p.roll = std::atan2(r(2, 1), r(2, 2));
  p.valid = true;
  return p;
}

// The configuration the daemon would run with: --config, or the defaults for the model.
inline config::Config make_config(const EvalOptions& o, const std::string& model, std::vector<std::string>& warnings) {
  if (o.config_path.empty()) return config::default_config_for_sensor(model, "");
  config::LoadResult r = config::load_config_file(o.config_path);
  if (!r.ok()) {
    std::string all;
    for (const auto& e : r.errors) all += e.to_string() + "\n";
    fail(all);
  }
  if (r.config.sensors.empty()) fail(o.config_path + ": no sensor configured");
  if (r.config.sensors[0].model != model) {
    warnings.push_back(fmt::format("{} configures model {}, the input is {}; used the input's model", o.config_path,
                                   r.config.sensors[0].model, model));
    r.config.sensors[0].model = model;
  }
  return r.config;
}

// The chain of the daemon plus a frame pool sized for it.
struct Chain {
  drivers::ImageGeometry geometry;
  pipeline::StageList stages;
  std::vector<pipeline::Frame> frames;
  std::unique_ptr<pipeline::runtime::Lane> lane;  // lanes >= 2
  pipeline::runtime::LaneRunner runner;
  std::vector<pipeline::runtime::StageSample> samples;  // the last frame's per-stage wall and CPU times

  Chain(const config::Config& cfg, const drivers::SensorModel& model, const drivers::Calibration& cal, int lanes = 2)
      : geometry(drivers::make_geometry(cal, model.columns_at(cfg.sensors[0].rpm), 1)),
        stages(pipeline::make_perception_stages(cfg, geometry)),
        frames(4),
        lane(lanes >= 2 ? std::make_unique<pipeline::runtime::Lane>() : nullptr),
        runner(stages, lane.get(), {geometry.rows, geometry.cols}),
        samples(stages.size()) {
    for (auto& f : frames) f.allocate(cfg, geometry.rows, geometry.cols, 1);
  }

  // Runs the stages on `f` and adds its wall time and the stages' summed thread CPU time (both lanes) to `rep`.
  void run(pipeline::Frame& f, EvalReport& rep) {
    const auto t0 = std::chrono::steady_clock::now();
    (void)runner.run_measured(f, samples);
    rep.ms_per_frame.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    int64_t cpu_ns = 0;
    for (const auto& s : samples) cpu_ns += s.cpu_ns;
    rep.cpu_ms_per_frame.push_back(static_cast<double>(cpu_ns) / 1e6);
  }
};

inline bool is_ground(const pipeline::Frame& f, std::size_t pixel) {
  return f.perception.point_label.size() > pixel &&
         f.perception.point_label[pixel] == static_cast<uint8_t>(pipeline::PointLabel::kGround);
}

inline void score_ground(const pipeline::Frame& f, const std::vector<GroundTruth>& truth, EvalReport& rep) {
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] == GroundTruth::kIgnore) continue;
    rep.ground.add(truth[i] == GroundTruth::kGround, is_ground(f, i));
  }
  rep.ground_scored = true;
}

// Vehicle pose from poses.csv at `t` (linear in position and angle between the two rows around it).
inline pipeline::EgoPose interpolate(const std::vector<PoseRow>& rows, int64_t t) {
  pipeline::EgoPose p;
  if (rows.empty()) return p;
  std::size_t k = 0;
  while (k + 2 < rows.size() && rows[k + 1].time_ns <= t) ++k;
  const PoseRow& a = rows[k];
  const PoseRow& b = rows.size() > 1 ? rows[k + 1] : rows[k];
  const double span = static_cast<double>(b.time_ns - a.time_ns);
  const double u = span > 0 ? static_cast<double>(t - a.time_ns) / span : 0.0;
  auto lerp = [u](double x, double y) { return x + (y - x) * u; };
  auto lerp_angle = [u](double x, double y) { return x + std::remainder(y - x, 2 * std::numbers::pi) * u; };
  p = {t, lerp(a.pose.x, b.pose.x), lerp(a.pose.y, b.pose.y), lerp(a.pose.z, b.pose.z),
       lerp_angle(a.pose.roll, b.pose.roll), lerp_angle(a.pose.pitch, b.pose.pitch),
       lerp_angle(a.pose.yaw, b.pose.yaw), true};
  return p;
}

inline EvalReport eval_sim(const EvalOptions& o) {
  EvalReport rep;
  rep.input = o.sim_dir;
  YAML::Node meta;
  try {
    meta = YAML::LoadFile(o.sim_dir + "/meta.yaml");
  } catch (const std::exception& e) {
    fail(o.sim_dir + "/meta.yaml: " + e.what());
  }
  const std::string model_id = meta["sensor"].as<std::string>("");
  const drivers::SensorModel* model = drivers::find_model(model_id);
  if (model == nullptr) fail(o.sim_dir + "/meta.yaml: unknown sensor '" + model_id + "'");
  rep.sensor = model_id;
  config::Config cfg = make_config(o, model_id, rep.notes);
  cfg.sensors[0].rpm = meta["rpm"].as<double>(600.0);
  const YAML::Node m = meta["mount"];
  if (!o.estimate_mount && !cfg.sensors[0].mount && m && m.IsSequence() && m.size() == 6)
    cfg.sensors[0].mount = config::Pose{m[0].as<double>(), m[1].as<double>(), m[2].as<double>(),
                                        m[3].as<double>(), m[4].as<double>(), m[5].as<double>()};
  std::vector<PoseRow> poses;
  std::string err;
  if (!read_poses_csv(o.sim_dir + "/poses.csv", poses, err)) fail(err);
  std::vector<int64_t> starts;
  for (const auto& p : poses) starts.push_back(p.time_ns);

  Chain chain(cfg, *model, model->nominal, o.lanes);
  ReplayOptions ro;
  ro.rpm = cfg.sensors[0].rpm;
  if (cfg.sensors[0].mount) ro.sensor_to_vehicle = pose_matrix(*cfg.sensors[0].mount);
  std::vector<TruthPoint> truth;
  std::vector<uint8_t> labels;
  std::vector<GroundTruth> gt;
  TruthIndex index;
  TruthGrid tgrid;
  bool grid_mismatch_noted = false;
  int mount_frames = 0;
  std::array<double, 3> mount_sum{};
  const ReplayStats st = replay_capture(
      o.sim_dir + "/capture.pcap", *model, model->nominal, chain.geometry, ro, chain.frames, [&](pipeline::Frame& f) {
        const int k = frame_of_scan(f.scan, starts);
        if (o.max_frames > 0 && rep.frames >= o.max_frames) return;
        f.pose = k >= 0 ? interpolate(poses, f.scan.start_time_ns) : pipeline::EgoPose{};
        if (k >= 0) {
          pipeline::sample_motion([&](int64_t t) { return interpolate(poses, t); }, f.scan.start_time_ns,
                                  f.scan.end_time_ns, f.motion);
        } else {
          f.motion.count = 0;
        }
        chain.run(f, rep);
        if (k < 0 || !f.scan.complete) return;  // lead-in / lead-out: run for the fusion, not scored
        ++rep.frames;
        if (!read_points(scan_file(o.sim_dir, "points", k), truth, err)) fail(err);
        index.build(truth);
        const MatchStats ms = label_pixels(f.scan.image, index, truth, model->distance_unit_m, labels);
        rep.points_matched += ms.matched;
        rep.points_unmatched += ms.unmatched;
        gt.assign(labels.size(), GroundTruth::kIgnore);
        for (std::size_t i = 0; i < labels.size(); ++i) {
          gt[i] = ground_truth_of(static_cast<PointLabel>(labels[i]), o.vegetation_nonground);
          if (labels[i] != 0 && gt[i] == GroundTruth::kIgnore) ++rep.points_ignored;
        }
        score_ground(f, gt, rep);
        if (!read_grid(scan_file(o.sim_dir, "grid", k), tgrid, err)) return;
        if (tgrid.rows != f.grid.rows || tgrid.cols != f.grid.cols || tgrid.vehicle_row != f.grid.vehicle_row ||
            tgrid.vehicle_col != f.grid.vehicle_col || std::abs(tgrid.cell_m - f.grid.cell_m) > 1e-6f) {
          if (!grid_mismatch_noted) rep.notes.push_back("truth grid geometry differs from the configured grid: not scored");
          grid_mismatch_noted = true;
          return;
        }
        for (std::size_t i = 0; i < tgrid.cls.size(); ++i)
          rep.grid.add(static_cast<pipeline::CellClass>(tgrid.cls[i]), static_cast<pipeline::CellClass>(f.grid.cls[i]));
        rep.grid_scored = true;
        if (o.on_grid) o.on_grid(k, tgrid, f);
        if (f.perception.mount.valid) {
          ++mount_frames;
          mount_sum[0] += f.perception.mount.height_m;
          mount_sum[1] += f.perception.mount.roll_deg;
          mount_sum[2] += f.perception.mount.pitch_deg;
        }
      });
  if (!st.error.empty()) fail(st.error);
  rep.notes.push_back(fmt::format("decoded {} data packets, {} scans ({} complete); {} rejected packets", st.data_packets,
                                  st.scans, st.complete_scans, st.rejected_packets));
  if (!cfg.sensors[0].mount) {
    rep.notes.push_back(
        mount_frames == 0
            ? std::string("no mounting pose configured: the pipeline estimated it (no valid estimate)")
            : fmt::format("no mounting pose configured: the pipeline estimated height {:.2f} m, roll {:.1f} deg, pitch "
                          "{:.1f} deg (mean of {} scored frames)",
                          mount_sum[0] / mount_frames, mount_sum[1] / mount_frames, mount_sum[2] / mount_frames,
                          mount_frames));
  }
  return rep;
}

inline EvalReport eval_kitti(const EvalOptions& o) {
  EvalReport rep;
  rep.input = o.kitti_bins.front();
  if (o.sensor.empty()) fail("--kitti-bin needs --sensor (e.g. hdl64e-s2)");
  const drivers::SensorModel* model = drivers::find_model(o.sensor);
  if (model == nullptr) fail("unknown sensor '" + o.sensor + "'");
  rep.sensor = o.sensor;
  if (!o.kitti_labels.empty() && o.kitti_labels.size() != o.kitti_bins.size())
    fail("--kitti-label must name one file per --kitti-bin file");
  config::Config cfg = make_config(o, o.sensor, rep.notes);
  if (!o.mount_text.empty()) {
    const auto mount = parse_pose(o.mount_text);
    if (!mount) fail("--mount: expected X,Y,Z,ROLL,PITCH,YAW (metres, degrees)");
    cfg.sensors[0].mount = mount;
  }
  std::vector<Eigen::Isometry3d> poses;
  std::string err;
  if (!o.poses_path.empty() && !read_kitti_poses(o.poses_path, poses, err)) fail(err);
  if (!o.kitti_calib.empty()) {  // SemanticKITTI poses are camera poses: T_velo = Tr^-1 * T_cam * Tr
    std::ifstream in(o.kitti_calib);
    std::string line;
    Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
    bool found = false;
    while (std::getline(in, line)) {
      if (line.rfind("Tr:", 0) != 0) continue;
      std::istringstream s(line.substr(3));
      for (int i = 0; i < 12; ++i) s >> tr(i / 4, i % 4);
      found = static_cast<bool>(s);
    }
    if (!found) fail(o.kitti_calib + ": no 'Tr:' line with 12 numbers");
    Eigen::Isometry3d t;
    t.matrix() = tr;
    for (auto& p : poses) p = t.inverse() * p * t;
  }
  Chain chain(cfg, *model, model->nominal, o.lanes);
  const bool in_vehicle_frame = cfg.sensors[0].mount.has_value();
  const Eigen::Isometry3f to_vehicle =
      in_vehicle_frame ? pose_matrix(*cfg.sensors[0].mount) : Eigen::Isometry3f::Identity();
  std::vector<KittiPoint> pts;
  std::vector<uint32_t> labels;
  std::vector<int32_t> source;
  std::vector<GroundTruth> gt;
  ProjectionStats total;
  for (std::size_t i = 0; i < o.kitti_bins.size(); ++i) {
    if (o.max_frames > 0 && rep.frames >= o.max_frames) break;
    if (!read_kitti_bin(o.kitti_bins[i], pts, err)) fail(err);
    pipeline::Frame& f = chain.frames[0];
    const ProjectionStats ps = project_points(pts, chain.geometry, f.scan.image, source);
    if (in_vehicle_frame) {  // the pipeline gets vehicle-frame points when a mount is configured, as from the assembler
      for (std::size_t px = 0; px < source.size(); ++px) {
        if (source[px] < 0) continue;
        const Eigen::Vector3f v = to_vehicle * Eigen::Vector3f(f.scan.image.x[px], f.scan.image.y[px], f.scan.image.z[px]);
        f.scan.image.x[px] = v.x();
        f.scan.image.y[px] = v.y();
        f.scan.image.z[px] = v.z();
      }
    }
    total.points += ps.points;
    total.projected += ps.projected;
    total.collisions += ps.collisions;
    total.outside_fov += ps.outside_fov;
    f.scan.sensor_id = 0;
    f.scan.sequence = i;
    f.scan.start_time_ns = static_cast<int64_t>(i) * 100'000'000;  // KITTI records at 10 Hz
    f.scan.end_time_ns = f.scan.start_time_ns + 100'000'000;
    f.scan.points = static_cast<uint32_t>(ps.projected);
    f.scan.complete = true;
    f.scan.frame = in_vehicle_frame ? drivers::ScanFrame::kVehicle : drivers::ScanFrame::kSensor;
    f.pose = i < poses.size() ? ego_from(poses[i], f.scan.start_time_ns) : pipeline::EgoPose{};
    chain.run(f, rep);
    ++rep.frames;
    rep.points_matched += ps.projected;
    if (o.kitti_labels.empty()) continue;
    if (!read_kitti_label(o.kitti_labels[i], labels, err)) fail(err);
    if (labels.size() != pts.size()) fail(o.kitti_labels[i] + ": label count differs from the point count");
    gt.assign(source.size(), GroundTruth::kIgnore);
    for (std::size_t px = 0; px < source.size(); ++px) {
      if (source[px] < 0) continue;
      gt[px] = ground_truth_of_kitti(labels[static_cast<std::size_t>(source[px])], o.vegetation_nonground);
      if (gt[px] == GroundTruth::kIgnore) ++rep.points_ignored;
    }
    score_ground(f, gt, rep);
  }
  rep.notes.push_back(fmt::format("range image from unordered points: {} of {} points kept, {} lost to pixel "
                                  "collisions (nearer kept), {} outside the beam fan",
                                  total.projected, total.points, total.collisions, total.outside_fov));
  if (poses.empty()) rep.notes.push_back("no poses: fusion assumed the vehicle still");
  if (o.kitti_labels.empty()) rep.notes.push_back("no labels: no ground scores");
  rep.notes.push_back("KITTI frames carry no drivable-grid truth: grid scores are null");
  return rep;
}

}  // namespace drivable::sim
