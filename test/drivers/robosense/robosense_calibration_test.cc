// angle.csv loading (spec §6): rs_driver's "vert[,horiz]" lines, nebula's header + id form, and errors that say
// file:line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "drivers/robosense/robosense.h"
#include "test/drivers/common/family_test_support.h"
#include "test/support/test_paths.h"

namespace drivable::drivers {
namespace {

const SensorModel& model_named(std::string_view id) { return test_support::model_in(robosense_models(), id); }

class AngleCsv : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("rsls_angle_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir);
    const auto path = dir / "angle.csv";
    std::ofstream(path) << text;
    paths_.push_back(dir);
    return path.string();
  }
  ~AngleCsv() override {
    for (const auto& p : paths_) std::filesystem::remove_all(p);
  }
  std::vector<std::filesystem::path> paths_;
};

std::string lines(int n, bool with_horizontal) {
  std::string text;
  for (int k = 0; k < n; ++k) {
    text += std::to_string(-15.0 + k * 0.5);
    if (with_horizontal) text += "," + std::to_string(0.1 * k);
    text += "\n";
  }
  return text;
}

TEST_F(AngleCsv, EmptyPathIsTheNominalTable) {
  const auto r = load_robosense_calibration(model_named("rs32"), "");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.calibration.nominal);
  EXPECT_EQ(r.calibration.laser[16].elevation_deg, -25.0f);
}

TEST_F(AngleCsv, RsDriverFormWithAndWithoutHorizontal) {
  const SensorModel& m = model_named("rs32");
  const auto path = write(lines(32, true));
  const auto r = load_robosense_calibration(m, path);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FALSE(r.calibration.nominal);
  EXPECT_EQ(r.calibration.source, path);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].elevation_deg, -13.5f);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].azimuth_offset_deg, 0.3f);
  EXPECT_EQ(r.calibration.laser[3].firing_offset_us, m.nominal.laser[3].firing_offset_us);  // timing stays
  const auto v = load_robosense_calibration(model_named("rs16"), write(lines(16, false)));
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_FLOAT_EQ(v.calibration.laser[15].azimuth_offset_deg, 0.0f);
}

TEST_F(AngleCsv, NebulaHeaderAndIdForm) {
  std::string text = "Laser id,Elevation,Azimuth\n";
  for (int k = 1; k <= 16; ++k) text += std::to_string(k) + "," + std::to_string(15 - 2 * (k - 1)) + ",0.5\n";
  const auto r = load_robosense_calibration(model_named("rs-helios-16p"), write(text));
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FLOAT_EQ(r.calibration.laser[0].elevation_deg, 15.0f);
  EXPECT_FLOAT_EQ(r.calibration.laser[15].elevation_deg, -15.0f);
  EXPECT_FLOAT_EQ(r.calibration.laser[15].azimuth_offset_deg, 0.5f);
}

TEST_F(AngleCsv, ErrorsNameFileAndLine) {
  const SensorModel& m = model_named("rs16");
  const auto few = write(lines(15, true));
  EXPECT_EQ(load_robosense_calibration(m, few).error, few + ":15: 15 lasers, rs16 has 16");
  const auto many = write(lines(17, true));
  EXPECT_EQ(load_robosense_calibration(m, many).error, many + ":17: more than 16 lasers for rs16");
  std::string bad_text = lines(16, true);
  bad_text.replace(bad_text.find('\n') + 1, 1, "x");
  const auto bad = write(bad_text);
  EXPECT_NE(load_robosense_calibration(m, bad).error.find(bad + ":2: expected"), std::string::npos);
  const auto wild = write("95,0\n" + lines(15, true));
  EXPECT_EQ(load_robosense_calibration(m, wild).error, wild + ":1: elevation outside [-90, 90] degrees");
  EXPECT_EQ(load_robosense_calibration(m, "/nonexistent/angle.csv").error, "/nonexistent/angle.csv:0: cannot open");
}

TEST_F(AngleCsv, TheSharedHelios16PFileWithTrailingTabs) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "robosense-helios/calib__nebula__RobosenseHelios16P.csv");
  const auto r = load_robosense_calibration(model_named("rs-helios-16p"), path.string());
  ASSERT_TRUE(r.ok()) << r.error;
  // MANIFEST / spec §6: 16 lines "elev,azi"; the first is 14.94, -4.05 and the last -8.01, 3.57.
  EXPECT_FLOAT_EQ(r.calibration.laser[0].elevation_deg, 14.94f);
  EXPECT_FLOAT_EQ(r.calibration.laser[0].azimuth_offset_deg, -4.05f);
  EXPECT_FLOAT_EQ(r.calibration.laser[15].elevation_deg, -8.01f);
  EXPECT_FLOAT_EQ(r.calibration.laser[15].azimuth_offset_deg, 3.57f);
  // It does not fit the 32-beam model.
  EXPECT_FALSE(load_robosense_calibration(model_named("rs-helios"), path.string()).ok());
}

}  // namespace
}  // namespace drivable::drivers
