// Velodyne calibration loaders: the shipped files of the real-capture folders against the spec's tables, and
// small hand-written files for units, signs and every error path.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "drivers/registry/registry.h"
#include "drivers/velodyne/velodyne.h"
#include "test/support/test_paths.h"
#include "test/support/temp_dir.h"

namespace drivable::drivers {
namespace {

// One directory per test process (removed at exit), so that parallel runs do not share files.
std::string write_temp(const std::string& name, const std::string& text) {
  static const drivable::test::TempDir dir("drvcore-calibration-test");
  return dir.write(name, text);
}

TEST(VelodyneCalibration, EmptyPathIsTheNominalTable) {
  const SensorModel& m = *find_model("vlp16");
  const CalibrationResult r = load_velodyne_calibration(m, "");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.calibration.nominal);
  EXPECT_EQ(r.calibration.lasers, 16);
  EXPECT_FLOAT_EQ(r.calibration.laser[0].elevation_deg, -15.0f);
}

TEST(VelodyneCalibration, NominalTablesFollowTheSpec) {
  // Spot values of lidar-packets.md §2.2-§2.6; rot_correction is subtracted, so the added offset is its negative.
  const SensorModel& vlp32 = *find_model("vlp32c");
  EXPECT_FLOAT_EQ(vlp32.nominal.laser[1].elevation_deg, -1.0f);
  EXPECT_FLOAT_EQ(vlp32.nominal.laser[1].azimuth_offset_deg, -4.2f);
  EXPECT_FLOAT_EQ(vlp32.nominal.laser[31].firing_offset_us, 2.304f * 15);
  const SensorModel& vls = *find_model("vls128");
  EXPECT_FLOAT_EQ(vls.nominal.laser[36].elevation_deg, -25.0f);
  EXPECT_FLOAT_EQ(vls.nominal.laser[15].azimuth_offset_deg, -6.354f);
  EXPECT_FLOAT_EQ(vls.nominal.laser[64].firing_offset_us, 2.665f * 9);  // group 8 after one maintenance slot
  const SensorModel& hires = *find_model("vlp16-hires");
  EXPECT_FLOAT_EQ(hires.nominal.laser[15].elevation_deg, 10.0f);
  const SensorModel& hdl32 = *find_model("hdl32e");
  EXPECT_FLOAT_EQ(hdl32.nominal.laser[31].firing_offset_us, 1.152f * 31);
  EXPECT_EQ(hdl32.groups_per_packet, 12);
  EXPECT_EQ(find_model("vlp16")->groups_per_packet, 24);
  EXPECT_EQ(find_model("vls128")->groups_per_packet, 3);
  EXPECT_EQ(find_model("hdl64e-s2")->groups_per_packet, 6);
}

TEST(VelodyneCalibration, RosYamlAndDbXmlOfTheSameSensorAgreeWithTheBuiltInTable) {
  struct Files {
    const char* model;
    const char* yaml;
    const char* xml;
  };
  for (const Files f : {Files{"hdl32e", "velodyne-hdl32e/calib__ros-velodyne__32db.yaml", "velodyne-hdl32e/calib__veloview__HDL-32.xml"},
                        Files{"vlp16", "velodyne-vlp16/calib__ros-velodyne__VLP16db.yaml", "velodyne-vlp16/calib__veloview__VLP-16.xml"},
                        Files{"vlp16", "velodyne-vlp16/calib__nebula__VLP16.yaml", "velodyne-vlp16/calib__veloview__VLP-16.xml"}}) {
    DRIVABLE_REQUIRE_REAL_CAPTURE(yaml, f.yaml);
    DRIVABLE_REQUIRE_REAL_CAPTURE(xml, f.xml);
    const SensorModel& m = *find_model(f.model);
    const CalibrationResult a = load_calibration(m, yaml.string());
    const CalibrationResult b = load_calibration(m, xml.string());
    ASSERT_TRUE(a.ok()) << a.error;
    ASSERT_TRUE(b.ok()) << b.error;
    EXPECT_FALSE(a.calibration.nominal);
    EXPECT_EQ(a.calibration.source, yaml.string());
    for (int l = 0; l < m.lasers; ++l) {
      const auto i = static_cast<std::size_t>(l);
      EXPECT_NEAR(a.calibration.laser[i].elevation_deg, m.nominal.laser[i].elevation_deg, 0.005) << f.yaml << " " << l;
      EXPECT_NEAR(b.calibration.laser[i].elevation_deg, m.nominal.laser[i].elevation_deg, 0.005) << f.xml << " " << l;
      EXPECT_NEAR(a.calibration.laser[i].azimuth_offset_deg, b.calibration.laser[i].azimuth_offset_deg, 1e-4);
      EXPECT_FLOAT_EQ(a.calibration.laser[i].firing_offset_us, m.nominal.laser[i].firing_offset_us);
    }
  }
}

TEST(VelodyneCalibration, RosYamlUnitsAndSigns) {
  // rot_correction 0.0733038 rad = 4.2 deg (subtracted), vert 0.0174533 rad = 1 deg, corrections in metres.
  std::string text = "num_lasers: 32\ndistance_resolution: 0.004\nlasers:\n";
  for (int l = 0; l < 32; ++l) {
    text += "- {laser_id: " + std::to_string(l) + ", rot_correction: " + (l == 1 ? "0.0733038" : "0.0") +
            ", vert_correction: 0.0174533, dist_correction: 1.5, dist_correction_x: " + (l == 2 ? "1.4" : "0.0") +
            ", dist_correction_y: " + (l == 2 ? "1.45" : "0.0") +
            ", vert_offset_correction: 0.2, horiz_offset_correction: -0.026}\n";
  }
  const SensorModel& m = *find_model("vlp32c");
  const CalibrationResult r = load_velodyne_calibration(m, write_temp("units.yaml", text));
  ASSERT_TRUE(r.ok()) << r.error;
  const LaserCalibration& l1 = r.calibration.laser[1];
  EXPECT_NEAR(l1.azimuth_offset_deg, -4.2, 1e-4);
  EXPECT_NEAR(l1.elevation_deg, 1.0, 1e-4);
  EXPECT_FLOAT_EQ(l1.distance_offset_m, 1.5f);
  EXPECT_FLOAT_EQ(l1.vert_offset_m, 0.2f);
  EXPECT_FLOAT_EQ(l1.horiz_offset_m, -0.026f);
  EXPECT_FALSE(l1.two_point);
  EXPECT_TRUE(r.calibration.laser[2].two_point);
  EXPECT_FLOAT_EQ(r.calibration.laser[2].dist_correction_y_m, 1.45f);
}

TEST(VelodyneCalibration, DbXmlUnitsAreCentimetresAndDegrees) {
  std::string text =
      "<?xml version=\"1.0\"?>\n<!DOCTYPE boost_serialization>\n<boost_serialization><DB><distLSB_>0.2</distLSB_>"
      "<points_><count>16</count>";
  for (int l = 0; l < 16; ++l) {
    text += "<item><px><id_>" + std::to_string(l) + "</id_><rotCorrection_>" + (l == 3 ? "-1.4" : "0") +
            "</rotCorrection_><vertCorrection_>" + std::to_string(-15 + 2 * l) +
            "</vertCorrection_><distCorrection_>120</distCorrection_><vertOffsetCorrection_>20</vertOffsetCorrection_>"
            "<horizOffsetCorection_>2.6</horizOffsetCorection_></px></item>";
  }
  text += "</points_></DB></boost_serialization>\n";
  const CalibrationResult r = load_velodyne_calibration(*find_model("vlp16"), write_temp("units.xml", text));
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FLOAT_EQ(r.calibration.laser[3].azimuth_offset_deg, 1.4f);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].elevation_deg, -9.0f);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].distance_offset_m, 1.2f);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].vert_offset_m, 0.2f);
  EXPECT_FLOAT_EQ(r.calibration.laser[3].horiz_offset_m, 0.026f);  // VLS-128.xml spelling accepted
}

TEST(VelodyneCalibration, ErrorsNameTheFileAndLine) {
  const SensorModel& m = *find_model("vlp16");
  auto expect_error = [&](const std::string& path, const std::string& needle) {
    const CalibrationResult r = load_velodyne_calibration(m, path);
    EXPECT_FALSE(r.ok()) << path;
    EXPECT_NE(r.error.find(path), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(needle), std::string::npos) << r.error;
  };
  expect_error("/nonexistent/calib.yaml", "no such file");
  expect_error(write_temp("calib.txt", "x"), "unknown calibration format");
  expect_error(write_temp("syntax.yaml", "lasers: [ {a: 1\n"), "YAML syntax");
  expect_error(write_temp("nolasers.yaml", "num_lasers: 16\n"), "no 'lasers' list");
  expect_error(write_temp("count.yaml", "num_lasers: 32\nlasers: []\n"), "num_lasers 32");
  std::string few = "lasers:\n";
  for (int l = 0; l < 15; ++l) few += "- {laser_id: " + std::to_string(l) + ", rot_correction: 0, vert_correction: 0}\n";
  expect_error(write_temp("few.yaml", few), "15 lasers listed");
  std::string dup = few + "- {laser_id: 3, rot_correction: 0, vert_correction: 0}\n";
  expect_error(write_temp("dup.yaml", dup), "listed twice");
  std::string missing = few + "- {laser_id: 15, rot_correction: 0}\n";
  expect_error(write_temp("missing.yaml", missing), "vert_correction");
  std::string bad = few + "- {laser_id: 15, rot_correction: zero, vert_correction: 0}\n";
  const CalibrationResult rb = load_velodyne_calibration(m, write_temp("bad.yaml", bad));
  ASSERT_FALSE(rb.ok());
  EXPECT_NE(rb.error.find("bad.yaml:17:"), std::string::npos) << rb.error;  // the line of the bad entry
  expect_error(write_temp("notdb.xml", "<a><b/></a>"), "not a db.xml");
  expect_error(write_temp("broken.xml", "<a><b></a>"), "XML");
}

}  // namespace
}  // namespace drivable::drivers
