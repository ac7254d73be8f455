// Motion compensation (deskew.h): returns taken while the vehicle moves land where a still snapshot would put them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "pipeline/stages/deskew.h"

namespace drivable::pipeline {
namespace {

constexpr double kPi = std::numbers::pi;

// Vehicle at time t (seconds): 10 m/s along x, yawing 0.5 rad/s, rolling as sin(t) * 0.05 rad.
EgoPose vehicle_at(int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  EgoPose p;
  p.time_ns = t_ns;
  p.x = 10.0 * t;
  p.y = 0.2 * t;
  p.yaw = 0.5 * t;
  p.roll = 0.05 * std::sin(2.0 * kPi * t / 0.7);
  p.pitch = -0.02 * t;
  p.valid = true;
  return p;
}

Eigen::Isometry3d matrix(const EgoPose& p) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(p.x, p.y, p.z));
  m.rotate(Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p.pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(p.roll, Eigen::Vector3d::UnitX()));
  return m;
}

TEST(Deskew, MotionPoseInterpolatesBetweenSamplesAndClampsOutside) {
  MotionSamples m;
  sample_motion([](int64_t t) { return vehicle_at(t); }, 0, 100'000'000, m);
  ASSERT_EQ(m.count, kMotionSamples);
  EXPECT_EQ(m.pose[kMotionSamples - 1].time_ns, 100'000'000);
  const EgoPose mid = motion_pose_at(m, 12'500'000);  // halfway between samples 0 and 1 (25 ms apart)
  EXPECT_NEAR(mid.x, 0.125, 1e-9);
  EXPECT_NEAR(mid.yaw, 0.5 * (m.pose[0].yaw + m.pose[1].yaw), 1e-12);
  EXPECT_DOUBLE_EQ(motion_pose_at(m, -5).x, m.pose[0].x);
  EXPECT_DOUBLE_EQ(motion_pose_at(m, 200'000'000).x, m.pose[kMotionSamples - 1].x);
  // Angles interpolate the short way round.
  MotionSamples w;
  w.count = 2;
  w.pose[0] = EgoPose{0, 0, 0, 0, 0, 0, kPi - 0.1, true};
  w.pose[1] = EgoPose{10, 0, 0, 0, 0, 0, -kPi + 0.1, true};
  EXPECT_NEAR(std::remainder(motion_pose_at(w, 5).yaw - kPi, 2 * kPi), 0.0, 1e-9);
}

TEST(Deskew, SampleMotionGivesNoSamplesWithoutAPoseSource) {
  MotionSamples m;
  m.count = 3;
  sample_motion([](int64_t) { return EgoPose{}; }, 0, 100, m);
  EXPECT_EQ(m.count, 0);
}

TEST(Deskew, ReturnsOfOneWorldPointMeetAfterDeskew) {
  // One world point P seen by 8 columns at 0..87.5 ms of a rotation that starts at t0 = 1 s; before deskew the
  // returns spread over metres (the vehicle moves 0.9 m and turns 2.5 degrees), after it they all sit where P lies
  // in the vehicle frame at the reference time (the rotation's start).
  const int64_t t0 = 1'000'000'000;
  drivers::RangeImage image;
  image.allocate(2, 8, 1);
  const Eigen::Vector3d world(30.0, 5.0, 0.3);
  for (int c = 0; c < 8; ++c) {
    const int64_t dt = 12'500'000LL * c;
    const Eigen::Vector3d p = matrix(vehicle_at(t0 + dt)).inverse() * world;
    for (int r = 0; r < 2; ++r) {
      const auto i = static_cast<std::size_t>(image.index(0, r, c));
      image.range_m[i] = static_cast<float>(p.norm());
      image.x[i] = static_cast<float>(p.x()), image.y[i] = static_cast<float>(p.y()), image.z[i] = static_cast<float>(p.z());
      image.time_offset_ns[i] = static_cast<uint32_t>(dt + 1000 * r);  // rows fire microseconds apart
    }
  }
  const auto dropout = static_cast<std::size_t>(image.index(0, 0, 3));
  image.range_m[dropout] = 0.0f;  // a dropout: the column takes its time from the next row
  const float dropout_x = image.x[dropout];
  const float spread_before = image.x[static_cast<std::size_t>(image.index(0, 1, 7))] - image.x[1];
  EXPECT_GT(std::abs(spread_before), 0.5f);

  MotionSamples m;
  sample_motion([](int64_t t) { return vehicle_at(t); }, t0, t0 + 100'000'000, m);
  std::vector<ColumnMotion> columns(8);
  EXPECT_EQ(deskew_image(m, vehicle_at(t0), t0, image, columns), 8);
  const Eigen::Vector3d expected = matrix(vehicle_at(t0)).inverse() * world;
  for (int c = 0; c < 8; ++c) {
    const auto i = static_cast<std::size_t>(image.index(0, 1, c));
    // The roll is a sine: linear interpolation between samples 25 ms apart leaves millimetres at 30 m.
    EXPECT_NEAR(image.x[i], expected.x(), 0.01) << c;
    EXPECT_NEAR(image.y[i], expected.y(), 0.01) << c;
    EXPECT_NEAR(image.z[i], expected.z(), 0.01) << c;
  }
  EXPECT_EQ(image.x[dropout], dropout_x) << "no return: left alone";
}

TEST(Deskew, TheStageMovesOnlyVehicleFrameScansWithPosesAndKeepsTheDeliveredCopy) {
  Frame f;
  f.scan.image.allocate(1, 4, 1);
  f.perception.skewed_x.assign(4, 0.0f), f.perception.skewed_y.assign(4, 0.0f), f.perception.skewed_z.assign(4, 0.0f);
  for (int c = 0; c < 4; ++c) {
    const auto i = static_cast<std::size_t>(c);
    f.scan.image.range_m[i] = 10.0f, f.scan.image.x[i] = 10.0f;
    f.scan.image.time_offset_ns[i] = static_cast<uint32_t>(25'000'000 * c);
  }
  sample_motion([](int64_t t) { return vehicle_at(t); }, 0, 100'000'000, f.motion);
  f.pose = vehicle_at(0);
  DeskewStage stage(4);
  f.scan.frame = drivers::ScanFrame::kSensor;
  stage.process(f);
  EXPECT_FALSE(f.perception.deskewed);
  EXPECT_EQ(f.scan.image.x[3], 10.0f);

  f.scan.frame = drivers::ScanFrame::kVehicle;
  stage.process(f);
  EXPECT_TRUE(f.perception.deskewed);
  EXPECT_GT(f.scan.image.x[3], 10.5f);  // taken 75 ms later, 0.75 m further on
  EXPECT_EQ(f.perception.skewed_x[3], 10.0f);

  f.motion.count = 0;  // no pose source
  f.scan.image.x[3] = 10.0f;
  stage.process(f);
  EXPECT_FALSE(f.perception.deskewed);
  EXPECT_EQ(f.scan.image.x[3], 10.0f);
}

}  // namespace
}  // namespace drivable::pipeline
