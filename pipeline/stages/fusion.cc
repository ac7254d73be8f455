#include "pipeline/stages/fusion.h"

#include <algorithm>
#include <cmath>

namespace drivable::pipeline {

Posteriors Posteriors::uniform(double right) noexcept {
  Posteriors out;
  for (auto& classifier : out.p) {
    classifier[0] = {right, 1.0 - right};  // says drivable
    classifier[1] = {1.0 - right, right};  // says not drivable
  }
  return out;
}

PlanarMotion PlanarMotion::between(const EgoPose& previous, const EgoPose& current) noexcept {
  PlanarMotion m;
  if (!previous.valid || !current.valid) return m;
  const double dx = current.x - previous.x, dy = current.y - previous.y;
  const double c = std::cos(previous.yaw), s = std::sin(previous.yaw);
  m.x = c * dx + s * dy;
  m.y = -s * dx + c * dy;
  m.yaw = current.yaw - previous.yaw;
  return m;
}

void move_previous(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                   std::span<uint8_t> moved) noexcept {
  if (motion.x == 0.0 && motion.y == 0.0 && motion.yaw == 0.0) {
    std::copy(previous.begin(), previous.end(), moved.begin());
    return;
  }
  const auto c = static_cast<float>(std::cos(motion.yaw)), s = static_cast<float>(std::sin(motion.yaw));
  const auto tx = static_cast<float>(motion.x), ty = static_cast<float>(motion.y);
  const float inv = 1.0f / grid.cell_m;
  for (int r = 0; r < grid.rows; ++r) {
    const float x = grid.centre_x(r);
    for (int col = 0; col < grid.cols; ++col) {
      const float y = grid.centre_y(col);
      const float px = c * x - s * y + tx, py = s * x + c * y + ty;
      const int pr = static_cast<int>(std::floor(px * inv)) + grid.vehicle_row;
      const int pc = static_cast<int>(std::floor(py * inv)) + grid.vehicle_col;
      moved[static_cast<std::size_t>(grid.index(r, col))] =
          grid.contains(pr, pc) ? previous[static_cast<std::size_t>(grid.index(pr, pc))] : uint8_t{0};
    }
  }
}

void bayes_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                  const Posteriors& posteriors, double lambda, std::span<uint8_t> drivable,
                  std::span<float> probability, FusionCounts& counts) noexcept {
  counts = FusionCounts{};
  // p1 and p2 depend only on the four binary inputs: tabulate the 16 combinations once.
  std::array<float, 16> p1_table{}, p2_table{};
  for (int code = 0; code < 16; ++code) {
    double p1 = 0.0, p2 = 0.0;
    for (int i = 0; i < kClassifiers; ++i) {
      const int j = ((code >> i) & 1) ? 0 : 1;
      const double w = i == 3 ? lambda : 1.0;
      p1 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][0];
      p2 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][1];
    }
    p1_table[static_cast<std::size_t>(code)] = static_cast<float>(p1);
    p2_table[static_cast<std::size_t>(code)] = static_cast<float>(p2);
  }
  std::array<int64_t, 16> decided{}, undecided{};
  const std::size_t n = drivable.size();
  for (std::size_t c = 0; c < n; ++c) {
    const int a = m1[c] ? 1 : 0, b = m2[c] ? 1 : 0, d = m3[c] ? 1 : 0;
    if ((a | b | d) == 0) {
      drivable[c] = 0;
      probability[c] = 0.0f;
      continue;
    }
    const auto code = static_cast<std::size_t>(a | (b << 1) | (d << 2) | ((b & d) << 3));
    const float p1 = p1_table[code], p2 = p2_table[code];
    const bool yes = p1 > p2;
    drivable[c] = yes ? 1 : 0;
    probability[c] = p1 / (p1 + p2);
    ++(yes ? decided : undecided)[code];
  }
  for (std::size_t code = 0; code < 16; ++code) {
    counts.candidates += decided[code] + undecided[code];
    counts.drivable += decided[code];
    for (int i = 0; i < kClassifiers; ++i) {
      const std::size_t j = ((code >> i) & 1u) ? 0 : 1;
      counts.in_drivable[static_cast<std::size_t>(i)][j] += decided[code];
      counts.in_other[static_cast<std::size_t>(i)][j] += undecided[code];
    }
  }
}

Posteriors estimate_posteriors(const FusionCounts& counts, double min_p, double max_p) noexcept {
  Posteriors out;
  // Eq. 26; the +1 of the paper's second denominator is applied to both so an empty A_d divides safely.
  const double drivable = static_cast<double>(counts.drivable) + 1.0;
  const double other = static_cast<double>(counts.candidates - counts.drivable) + 1.0;
  for (std::size_t i = 0; i < kClassifiers; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double t1 = static_cast<double>(counts.in_drivable[i][j]) / drivable;
      const double t2 = static_cast<double>(counts.in_other[i][j]) / other;
      const double sum = t1 + t2;
      // Eqs. 27-29; with no evidence at all the classifier says nothing (0.5).
      const double q1 = sum > 0.0 ? t1 / sum : 0.5;
      const double q2 = sum > 0.0 ? t2 / sum : 0.5;
      out.p[i][j] = {std::clamp(q1, min_p, max_p), std::clamp(q2, min_p, max_p)};
    }
  }
  return out;
}

Posteriors mean_posteriors(std::span<const Posteriors> history) noexcept {
  Posteriors out;
  if (history.empty()) return out;
  for (const Posteriors& h : history) {
    for (std::size_t i = 0; i < kClassifiers; ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        for (std::size_t k = 0; k < 2; ++k) out.p[i][j][k] += h.p[i][j][k];
      }
    }
  }
  const double scale = 1.0 / static_cast<double>(history.size());
  for (auto& classifier : out.p) {
    for (auto& given : classifier) {
      for (double& v : given) v *= scale;
    }
  }
  return out;
}

void vote_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3, int v_th,
                 std::span<uint8_t> drivable, std::span<float> probability) noexcept {
  const std::size_t n = drivable.size();
  for (std::size_t c = 0; c < n; ++c) {
    const int votes = (m1[c] ? 1 : 0) + (m2[c] ? 1 : 0) + (m3[c] ? 1 : 0);
    drivable[c] = votes >= v_th ? 1 : 0;
    probability[c] = static_cast<float>(votes) / 3.0f;
  }
}

}  // namespace drivable::pipeline
