// Pose providers: interpolation (position and wrapped angles), the no-extrapolation rule, poses.csv parsing
// and its errors, and UDP pose messages over loopback.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <gtest/gtest.h>

#include "pipeline/runtime/pose_provider.h"
#include "test/support/temp_dir.h"

namespace drivable::pipeline::runtime {
namespace {

EgoPose pose(int64_t t, double x, double yaw) {
  EgoPose p;
  p.time_ns = t;
  p.x = x;
  p.yaw = yaw;
  p.valid = true;
  return p;
}

TEST(PoseInterpolation, LinearInPositionShortestWayInAngle) {
  const auto a = pose(0, 0.0, std::numbers::pi - 0.1);
  const auto b = pose(100, 10.0, -std::numbers::pi + 0.1);  // 0.2 rad further, across +-pi
  const auto m = interpolate_pose(a, b, 50);
  EXPECT_NEAR(m.x, 5.0, 1e-12);
  EXPECT_NEAR(std::abs(m.yaw), std::numbers::pi, 1e-9);
  EXPECT_TRUE(m.valid);
  EXPECT_NEAR(interpolate_pose(a, b, 25).yaw, std::numbers::pi - 0.05, 1e-9);
}

TEST(PoseTrack, NeverExtrapolatesFar) {
  const std::vector<EgoPose> track = {pose(1'000'000'000, 0, 0), pose(1'100'000'000, 1, 0)};
  EXPECT_NEAR(pose_from_track(track, 1'050'000'000).x, 0.5, 1e-12);
  EXPECT_TRUE(pose_from_track(track, 1'400'000'000).valid);  // held within 0.5 s of the last sample
  EXPECT_NEAR(pose_from_track(track, 1'400'000'000).x, 1.0, 1e-12);
  EXPECT_FALSE(pose_from_track(track, 1'700'000'000).valid);
  EXPECT_FALSE(pose_from_track(track, 100'000'000).valid);
  EXPECT_FALSE(pose_from_track({}, 0).valid);
  const std::vector<EgoPose> gap = {pose(0, 0, 0), pose(5'000'000'000, 5, 0)};
  EXPECT_FALSE(pose_from_track(gap, 2'500'000'000).valid);
}

// One directory per test process (removed at exit), so that parallel runs do not share files.
std::filesystem::path write_csv(const std::string& name, const std::string& text) {
  static const drivable::test::TempDir dir("drivable-pose-test");
  return dir.write(name, text);
}

TEST(CsvPoses, ParsesAndInterpolates) {
  const auto p = write_csv("drivable-poses-ok.csv",
                           "time_ns,x,y,z,roll,pitch,yaw\n# comment\n1000000000,0,0,0,0,0,0\n"
                           "1100000000,2,4,0,0,0,0.5\n");
  CsvPoseProvider csv(p.string());
  EXPECT_EQ(csv.size(), 2u);
  const auto m = csv.pose_at(1'050'000'000);
  EXPECT_TRUE(m.valid);
  EXPECT_NEAR(m.x, 1.0, 1e-12);
  EXPECT_NEAR(m.y, 2.0, 1e-12);
  EXPECT_NEAR(m.yaw, 0.25, 1e-12);
  EXPECT_FALSE(csv.pose_at(5'000'000'000).valid);
  EXPECT_EQ(csv.counters().invalid_lookups, 1u);
}

TEST(CsvPoses, ErrorsNameTheLine) {
  const auto bad = write_csv("drivable-poses-bad.csv", "1000,0,0,0,0,0,0\n2000,0,0,zero,0,0,0\n");
  try {
    CsvPoseProvider csv(bad.string());
    FAIL() << "accepted a bad number";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  const auto backwards = write_csv("drivable-poses-back.csv", "2000,0,0,0,0,0,0\n1000,0,0,0,0,0,0\n");
  EXPECT_THROW(CsvPoseProvider(backwards.string()), std::runtime_error);
  const auto short_line = write_csv("drivable-poses-short.csv", "2000,0,0,0\n");
  EXPECT_THROW(CsvPoseProvider(short_line.string()), std::runtime_error);
  EXPECT_THROW(CsvPoseProvider("/nonexistent/poses.csv"), std::runtime_error);
}

TEST(PoseMessage, RoundTripsAndRejectsGarbage) {
  uint8_t buf[kPoseMessageBytes];
  auto p = pose(123456789, 1.5, -0.5);
  p.z = 0.25;
  write_pose_message(p, buf);
  EgoPose back;
  ASSERT_TRUE(parse_pose_message(buf, back));
  EXPECT_EQ(back.time_ns, 123456789);
  EXPECT_EQ(back.x, 1.5);
  EXPECT_EQ(back.z, 0.25);
  EXPECT_EQ(back.yaw, -0.5);
  EXPECT_TRUE(back.valid);
  buf[0] ^= 1;
  EXPECT_FALSE(parse_pose_message(buf, back));
  EXPECT_FALSE(parse_pose_message(std::span<const uint8_t>(buf, 10), back));
}

TEST(UdpPoses, ReceivesOverLoopback) {
  UdpPoseProvider provider("127.0.0.1", 0);
  ASSERT_NE(provider.local_port(), 0);
  boost::asio::io_context io;
  boost::asio::ip::udp::socket tx(io, boost::asio::ip::udp::v4());
  const boost::asio::ip::udp::endpoint to(boost::asio::ip::make_address_v4("127.0.0.1"), provider.local_port());
  uint8_t buf[kPoseMessageBytes];
  write_pose_message(pose(1'000'000'000, 0.0, 0.0), buf);
  tx.send_to(boost::asio::buffer(buf), to);
  write_pose_message(pose(1'200'000'000, 4.0, 0.0), buf);
  tx.send_to(boost::asio::buffer(buf), to);
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  tx.send_to(boost::asio::buffer(junk), to);
  for (int k = 0; k < 200 && provider.counters().samples + provider.counters().rejected < 3; ++k) {
    provider.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(provider.counters().samples, 2u);
  EXPECT_EQ(provider.counters().rejected, 1u);
  const auto m = provider.pose_at(1'100'000'000);
  EXPECT_TRUE(m.valid);
  EXPECT_NEAR(m.x, 2.0, 1e-12);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
