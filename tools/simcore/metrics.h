// Scores of drivable-eval (docs/evaluation.md): ground segmentation per point and the drivable grid per cell
// against truth, time per frame, and the text / JSON report. Scores with an empty denominator are null, never 0.
#pragma once

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/stages/stage.h"
#include "tools/simcore/world.h"

namespace drivable::sim {

// Confusion counts of one binary question ("is it X?").
struct Counts {
  uint64_t tp = 0, fp = 0, fn = 0, tn = 0;

  void add(bool truth, bool predicted) noexcept {
    if (truth) (predicted ? tp : fn) += 1;
    else (predicted ? fp : tn) += 1;
  }
  void merge(const Counts& o) noexcept {
    tp += o.tp;
    fp += o.fp;
    fn += o.fn;
    tn += o.tn;
  }
  [[nodiscard]] uint64_t total() const noexcept { return tp + fp + fn + tn; }
  [[nodiscard]] std::optional<double> precision() const noexcept { return ratio(tp, tp + fp); }
  [[nodiscard]] std::optional<double> recall() const noexcept { return ratio(tp, tp + fn); }
  [[nodiscard]] std::optional<double> f1() const noexcept { return ratio(2 * tp, 2 * tp + fp + fn); }
  [[nodiscard]] std::optional<double> accuracy() const noexcept { return ratio(tp + tn, total()); }
  [[nodiscard]] std::optional<double> iou() const noexcept { return ratio(tp, tp + fp + fn); }

 private:
  static std::optional<double> ratio(uint64_t a, uint64_t b) noexcept {
    if (b == 0) return std::nullopt;
    return static_cast<double>(a) / static_cast<double>(b);
  }
};

enum class GroundTruth : uint8_t { kIgnore, kGround, kNonGround };

// Simulator labels: road and other ground are ground; obstacles, holes and noise are not; vegetation is left out
// unless counted as non-ground (the same choice as SemanticKITTI class 70 below).
inline GroundTruth ground_truth_of(PointLabel l, bool vegetation_is_nonground) noexcept {
  switch (l) {
    case PointLabel::kGroundRoad:
    case PointLabel::kGroundOther: return GroundTruth::kGround;
    case PointLabel::kObstacle:
    case PointLabel::kNegativeObstacle:
    case PointLabel::kNoise: return GroundTruth::kNonGround;
    case PointLabel::kVegetation: return vegetation_is_nonground ? GroundTruth::kNonGround : GroundTruth::kIgnore;
    case PointLabel::kNone: break;
  }
  return GroundTruth::kIgnore;
}

// SemanticKITTI: the semantic id is the low 16 bits. Ground = road 40, parking 44, sidewalk 48, other-ground 49,
// lane-marking 60, terrain 72; unlabeled 0 and outlier 1 ignored; vegetation 70 ignored unless asked (as the
// double-projection paper scores it). Everything else, moving classes (252..259) included, is non-ground.
inline GroundTruth ground_truth_of_kitti(uint32_t label, bool vegetation_is_nonground) noexcept {
  const uint32_t id = label & 0xFFFFu;
  switch (id) {
    case 40: case 44: case 48: case 49: case 60: case 72: return GroundTruth::kGround;
    case 0: case 1: return GroundTruth::kIgnore;
    case 70: return vegetation_is_nonground ? GroundTruth::kNonGround : GroundTruth::kIgnore;
    default: return GroundTruth::kNonGround;
  }
}

// Per-cell grid scores over cells whose truth is known (truth unknown = not observable, left out).
struct GridCounts {
  Counts drivable, obstacle, not_drivable;
  uint64_t scored_cells = 0;
  uint64_t predicted_in_unknown = 0;  // cells the method called drivable or obstacle where truth is unobservable

  void add(pipeline::CellClass truth, pipeline::CellClass predicted) noexcept {
    using pipeline::CellClass;
    if (truth == CellClass::kUnknown) {
      if (predicted == CellClass::kDrivable || predicted == CellClass::kObstacle) ++predicted_in_unknown;
      return;
    }
    ++scored_cells;
    drivable.add(truth == CellClass::kDrivable, predicted == CellClass::kDrivable);
    obstacle.add(truth == CellClass::kObstacle, predicted == CellClass::kObstacle);
    not_drivable.add(truth == CellClass::kGroundNotDrivable, predicted == CellClass::kGroundNotDrivable);
  }
  void merge(const GridCounts& o) noexcept {
    drivable.merge(o.drivable);
    obstacle.merge(o.obstacle);
    not_drivable.merge(o.not_drivable);
    scored_cells += o.scored_cells;
    predicted_in_unknown += o.predicted_in_unknown;
  }
};

// Nearest-rank percentile (p in [0, 100]) of the samples; nullopt when there are none.
inline std::optional<double> percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  const auto i = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size()))) - 1;
  return v[i];
}

struct EvalReport {
  std::string input;               // what was evaluated (folder or first file)
  std::string sensor;
  int frames = 0;
  bool ground_scored = false;      // truth and a pipeline result were both there
  Counts ground;
  bool grid_scored = false;
  GridCounts grid;
  std::vector<double> ms_per_frame;  // pipeline time per frame, milliseconds, wall clock
  // Thread CPU time of the stages per frame, milliseconds, summed over both lanes: what the frame cost, without the
  // time the threads were preempted by other work on the machine.
  std::vector<double> cpu_ms_per_frame;
  uint64_t points_matched = 0;     // decoded or projected points with a truth label
  uint64_t points_unmatched = 0;   // decoded points without a matching truth point
  uint64_t points_ignored = 0;     // truth says ignore (unlabelled, vegetation by default)
  std::vector<std::string> notes;  // honest remarks: missing pipeline, projection collisions, ...
};

namespace report_detail {
inline std::string num(const std::optional<double>& v) { return v ? fmt::format("{:.6f}", *v) : "null"; }
inline std::string pct(const std::optional<double>& v) { return v ? fmt::format("{:6.2f} %", 100.0 * *v) : "   n/a  "; }
inline std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      o += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
      continue;
    }
    o += c;
  }
  return o;
}
inline std::string class_json(const Counts& c, bool scored) {
  if (!scored) return R"({"precision": null, "recall": null, "iou": null})";
  return fmt::format(R"({{"precision": {}, "recall": {}, "iou": {}, "tp": {}, "fp": {}, "fn": {}}})", num(c.precision()),
                     num(c.recall()), num(c.iou()), c.tp, c.fp, c.fn);
}
}  // namespace report_detail

inline std::string to_json(const EvalReport& r) {
  using namespace report_detail;
  const Counts& g = r.ground;
  std::string ground = r.ground_scored
                           ? fmt::format(R"({{"precision": {}, "recall": {}, "f1": {}, "accuracy": {}, "points": {}}})",
                                         num(g.precision()), num(g.recall()), num(g.f1()), num(g.accuracy()), g.total())
                           : R"({"precision": null, "recall": null, "f1": null, "accuracy": null})";
  std::string grid = fmt::format(R"({{"drivable": {}, "obstacle": {}, "ground_not_drivable": {}, "scored_cells": {}, )"
                                 R"("predicted_in_unknown": {}}})",
                                 class_json(r.grid.drivable, r.grid_scored), class_json(r.grid.obstacle, r.grid_scored),
                                 class_json(r.grid.not_drivable, r.grid_scored),
                                 r.grid_scored ? std::to_string(r.grid.scored_cells) : "null",
                                 r.grid_scored ? std::to_string(r.grid.predicted_in_unknown) : "null");
  std::string notes = "[";
  for (std::size_t i = 0; i < r.notes.size(); ++i) notes += (i ? ", \"" : "\"") + escape(r.notes[i]) + "\"";
  notes += "]";
  return fmt::format(R"({{"input": "{}", "sensor": "{}", "frames": {}, "ground": {}, "grid": {}, )"
                     R"("ms_per_frame": {{"p50": {}, "p99": {}}}, "cpu_ms_per_frame": {{"p50": {}, "p99": {}}}, )"
                     R"("points": {{"matched": {}, "unmatched": {}, "ignored": {}}}, "notes": {}}})",
                     escape(r.input), escape(r.sensor), r.frames, ground, grid, num(percentile(r.ms_per_frame, 50)),
                     num(percentile(r.ms_per_frame, 99)), num(percentile(r.cpu_ms_per_frame, 50)),
                     num(percentile(r.cpu_ms_per_frame, 99)), r.points_matched, r.points_unmatched, r.points_ignored,
                     notes) +
         "\n";
}

inline std::string to_text(const EvalReport& r) {
  using namespace report_detail;
  std::string s = fmt::format("input   {}\nsensor  {}\nframes  {}\n", r.input, r.sensor, r.frames);
  s += fmt::format("points  {} matched to truth, {} without truth, {} ignored\n", r.points_matched, r.points_unmatched,
                   r.points_ignored);
  const Counts& g = r.ground;
  s += fmt::format("ground  precision {}  recall {}  F1 {}  accuracy {}\n", pct(r.ground_scored ? g.precision() : std::nullopt),
                   pct(r.ground_scored ? g.recall() : std::nullopt), pct(r.ground_scored ? g.f1() : std::nullopt),
                   pct(r.ground_scored ? g.accuracy() : std::nullopt));
  auto row = [&](const char* name, const Counts& c) {
    s += fmt::format("grid    {:<20} precision {}  recall {}  IoU {}\n", name,
                     pct(r.grid_scored ? c.precision() : std::nullopt), pct(r.grid_scored ? c.recall() : std::nullopt),
                     pct(r.grid_scored ? c.iou() : std::nullopt));
  };
  row("drivable", r.grid.drivable);
  row("obstacle", r.grid.obstacle);
  row("ground-not-drivable", r.grid.not_drivable);
  const auto p50 = percentile(r.ms_per_frame, 50), p99 = percentile(r.ms_per_frame, 99);
  const auto cpu50 = percentile(r.cpu_ms_per_frame, 50), cpu99 = percentile(r.cpu_ms_per_frame, 99);
  s += p50 ? fmt::format("time    {:.2f} ms per frame p50, {:.2f} ms p99", *p50, *p99) : "time    n/a";
  s += cpu50 ? fmt::format(" (wall); CPU {:.2f} ms p50, {:.2f} ms p99\n", *cpu50, *cpu99) : "\n";
  for (const auto& n : r.notes) s += "note    " + n + "\n";
  return s;
}

}  // namespace drivable::sim
