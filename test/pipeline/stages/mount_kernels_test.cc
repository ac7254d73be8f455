// fit_ground_plane's candidate selection with each kernel (mount_estimator.h, the overload with FrontSimd): the
// candidates are the lowest return of every polar bin as the header defines it (azimuth_bin of polar.h, 1-metre
// rings), the first one on equal heights, and every kernel gives the same candidates and plane bit for bit, also
// with NaN / infinite coordinates, points on the band edges and counts that are not multiples of 4 or 8; the tilt
// vote and the levelling give with each kernel what their definitions give.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "pipeline/stages/mount_estimator.h"
#include "pipeline/stages/polar.h"

namespace drivable::pipeline {
namespace {

struct Cloud {
  std::vector<float> x, y, z, r;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
  void add(float px, float py, float pz, float pr) {
    x.push_back(px), y.push_back(py), z.push_back(pz), r.push_back(pr);
  }
};

// A ground 1.6 m below the origin with noise, some raised points, equal heights and odd values.
Cloud noisy_ground(unsigned seed, int n) {
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  Cloud c;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-34.0f, 34.0f), noise(-0.03f, 0.03f), share(0.0f, 1.0f);
  for (int i = 0; i < n; ++i) {
    const float px = u(rng), py = u(rng), s = share(rng);
    const float pz = s < 0.1f ? 0.5f : s < 0.15f ? -1.6f : -1.6f + 0.02f * px + noise(rng);  // -1.6: ties
    c.add(px, py, pz, s < 0.08f ? 0.0f : s < 0.09f ? kNan : 5.0f);
  }
  // Band edges, the axes, the origin and non-finite values.
  for (float d : {1.5f, std::nextafter(1.5f, 0.0f), 30.0f, std::nextafter(30.0f, 0.0f), 29.5f, 2.0f}) {
    for (float a : {0.0f, 1.5707964f, 3.1415927f, -1.5707964f, 0.1745329f, 0.7853982f}) {
      c.add(d * std::cos(a), d * std::sin(a), -1.7f, 3.0f);
    }
  }
  for (float v : {kNan, kInf, -kInf, 0.0f, -0.0f}) {
    c.add(v, 3.0f, -1.6f, 2.0f);
    c.add(3.0f, v, -1.6f, 2.0f);
    c.add(4.0f, 4.0f, v, 2.0f);
  }
  c.add(0.0f, 0.0f, -1.6f, 1.0f);
  return c;
}

// The header's definition, point by point.
std::array<int32_t, kPlaneBins> reference_candidates(const Cloud& c, const PlaneFitParams& p) {
  std::array<int32_t, kPlaneBins> best;
  best.fill(-1);
  const float ring_m = (p.max_distance_m - p.min_distance_m) / static_cast<float>(kPlaneRings);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    if (!(c.r[i] > 0.0f)) continue;
    const float r2 = c.x[i] * c.x[i] + c.y[i] * c.y[i];
    if (!(r2 >= p.min_distance_m * p.min_distance_m && r2 < p.max_distance_m * p.max_distance_m)) continue;
    const int ring = std::min(kPlaneRings - 1, static_cast<int>((std::sqrt(r2) - p.min_distance_m) / ring_m));
    const auto b = static_cast<std::size_t>(azimuth_bin(c.y[i], c.x[i], kPlaneSectors) * kPlaneRings + ring);
    if (best[b] < 0 || c.z[i] < c.z[static_cast<std::size_t>(best[b])]) best[b] = static_cast<int32_t>(i);
  }
  return best;
}

bool same_plane(const PlaneFit& a, const PlaneFit& b) {
  return a.valid == b.valid && a.inliers == b.inliers && std::memcmp(&a.nx, &b.nx, sizeof(float)) == 0 &&
         std::memcmp(&a.ny, &b.ny, sizeof(float)) == 0 && std::memcmp(&a.nz, &b.nz, sizeof(float)) == 0 &&
         std::memcmp(&a.d, &b.d, sizeof(float)) == 0 && std::memcmp(&a.rms_m, &b.rms_m, sizeof(float)) == 0;
}

TEST(MountKernels, EveryKernelPicksTheDefinedCandidatesAndTheSamePlane) {
  for (const int n : {3, 8, 1001, 20000}) {
    const Cloud c = noisy_ground(static_cast<unsigned>(n), n);
    for (const PlaneFitParams params : {PlaneFitParams{}, PlaneFitParams{.search_tilt_deg = 16.0f}}) {
      SCOPED_TRACE(testing::Message() << "points " << c.x.size() << " search " << params.search_tilt_deg);
      const auto want = reference_candidates(c, params);
      std::array<int32_t, kPlaneBins> base{}, wide{};
      const PlaneFit base_fit = fit_ground_plane(c.view(), params, base, FrontSimd::kBaseline);
      const PlaneFit wide_fit = fit_ground_plane(c.view(), params, wide, FrontSimd::kAvx2);
      EXPECT_EQ(base, want);
      EXPECT_EQ(wide, want);
      EXPECT_TRUE(same_plane(base_fit, wide_fit));
      if (n >= 1001) {  // most bins hold a ground point (a tenth of the points are raised to z = 0.5)
        int bins = 0, ground = 0;
        for (int32_t i : want) {
          if (i < 0) continue;
          ++bins;
          if (c.z[static_cast<std::size_t>(i)] < 0.0f) ++ground;
        }
        EXPECT_GT(ground, bins * 3 / 4);
      }
    }
  }
}

// vote_ground_plane as mount_estimator.h describes it, one candidate at a time: 4 cm height bins from 0.2 m, weight
// 1 / horizontal distance, tilts in 2-degree steps, then 0.5-degree steps around the best, the lowest window with
// at least kLowerPlaneShare of the best window's weight.
PlaneFit reference_vote(const Cloud& c, const std::array<int32_t, kPlaneBins>& candidates, float max_tilt_deg) {
  constexpr float kMinH = 0.2f, kBinH = 0.04f, kDeg = std::numbers::pi_v<float> / 180.0f;
  constexpr int kBinsH = 95;
  std::vector<std::size_t> idx;
  for (int32_t i : candidates) {
    if (i >= 0) idx.push_back(static_cast<std::size_t>(i));
  }
  std::array<float, kBinsH> hist{};
  const auto vote = [&](float roll, float pitch, int& best_bin) {
    const float nx = -std::sin(pitch), ny = std::sin(roll) * std::cos(pitch), nz = std::cos(roll) * std::cos(pitch);
    hist.fill(0.0f);
    for (std::size_t i : idx) {
      const float h = -(nx * c.x[i] + ny * c.y[i] + nz * c.z[i]);
      const float q = (h - kMinH) / kBinH;  // checked before the cast: NaN or huge would be undefined there
      if (!(h >= kMinH) || !(q < static_cast<float>(kBinsH))) continue;
      const int b = static_cast<int>(q);
      if (b < kBinsH) hist[static_cast<std::size_t>(b)] += 1.0f / std::max(1.0f, std::hypot(c.x[i], c.y[i]));
    }
    float best = 0.0f;
    best_bin = -1;
    for (std::size_t b = 1; b + 1 < kBinsH; ++b) {
      const float w = hist[b - 1] + hist[b] + hist[b + 1];
      if (w > best) best = w, best_bin = static_cast<int>(b);
    }
    return best;
  };
  float best = -1.0f, best_roll = 0.0f, best_pitch = 0.0f;
  int bin = -1;
  const auto search = [&](float r0, float p0, float span, float step) {
    for (float r = r0 - span; r <= r0 + span + 1e-4f; r += step) {
      for (float p = p0 - span; p <= p0 + span + 1e-4f; p += step) {
        int b = -1;
        const float w = vote(r * kDeg, p * kDeg, b);
        if (w > best) best = w, best_roll = r, best_pitch = p, bin = b;
      }
    }
  };
  PlaneFit out;
  if (idx.size() < 3) return out;
  search(0.0f, 0.0f, std::ceil(max_tilt_deg / 2.0f) * 2.0f, 2.0f);
  search(best_roll, best_pitch, 1.5f, 0.5f);
  if (bin < 0) return out;
  (void)vote(best_roll * kDeg, best_pitch * kDeg, bin);
  int chosen = bin;
  for (int b = kBinsH - 2; b > bin; --b) {
    const auto u = static_cast<std::size_t>(b);
    if (hist[u - 1] + hist[u] + hist[u + 1] >= kLowerPlaneShare * best) {
      chosen = b;
      break;
    }
  }
  out.valid = true;
  out.nx = -std::sin(best_pitch * kDeg);
  out.ny = std::sin(best_roll * kDeg) * std::cos(best_pitch * kDeg);
  out.nz = std::cos(best_roll * kDeg) * std::cos(best_pitch * kDeg);
  out.d = kMinH + (static_cast<float>(chosen) + 0.5f) * kBinH;
  return out;
}

TEST(MountKernels, EveryKernelVotesTheDefinedPlane) {
  for (const int n : {2, 9, 1001, 20000}) {
    const Cloud c = noisy_ground(static_cast<unsigned>(7 * n), n);
    const auto candidates = reference_candidates(c, PlaneFitParams{});
    const PlaneFit want = reference_vote(c, candidates, 16.0f);
    SCOPED_TRACE(testing::Message() << "points " << c.x.size());
    EXPECT_TRUE(same_plane(vote_ground_plane(c.view(), candidates, 16.0f, FrontSimd::kBaseline), want));
    EXPECT_TRUE(same_plane(vote_ground_plane(c.view(), candidates, 16.0f, FrontSimd::kAvx2), want));
    if (n >= 1001) {
      // Known answers, independent of the search reference_vote shares with mount_estimator.cc: noisy_ground's
      // ground lies 1.6 m down and rises 2 cm per metre of x, a unit normal of about (-0.02, 0, 1); the fine search
      // steps 0.5 degrees (0.0087 in a component).
      ASSERT_TRUE(want.valid);
      EXPECT_NEAR(want.d, 1.6f, 0.1f);
      EXPECT_NEAR(want.nx, -0.02f, 0.009f);
      EXPECT_NEAR(want.ny, 0.0f, 0.009f);
      EXPECT_NEAR(want.nz, 1.0f, 0.001f);
    }
  }
}

TEST(MountKernels, EveryKernelLevelsEachPointAsTheFormula) {
  const Cloud c = noisy_ground(3, 1003);
  const std::array<float, 9> m{0.99f, 0.01f, 0.12f, 0.0f, 0.98f, -0.2f, -0.12f, 0.2f, 0.97f};
  for (const FrontSimd simd : {FrontSimd::kBaseline, FrontSimd::kAvx2}) {
    std::vector<float> x(c.x.size()), y(c.x.size()), z(c.x.size());
    level_points(c.view(), m, 1.7f, x, y, z, simd);
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      const float px = c.x[i], py = c.y[i], pz = c.z[i];
      const float want[3] = {m[0] * px + m[1] * py + m[2] * pz, m[3] * px + m[4] * py + m[5] * pz,
                             m[6] * px + m[7] * py + m[8] * pz + 1.7f};
      const float got[3] = {x[i], y[i], z[i]};
      ASSERT_EQ(std::memcmp(want, got, sizeof want), 0) << "point " << i << " kernel " << static_cast<int>(simd);
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
