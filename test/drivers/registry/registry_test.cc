// The registry: every model identifier of the issue, each with a decoder, an encoder and a sane table.
#include "drivers/registry/registry.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "config/loader.h"
#include "drivers/common/scan_assembler.h"

namespace drivable::drivers {
namespace {

// The issue's list, in its order.
const char* const kIssueModels[] = {"vlp16",    "vlp16-hires", "vlp32c",   "hdl32e",       "hdl64e-s2", "hdl64e-s3",
                                    "vls128",   "rs16",        "rs32",     "rs-helios",    "rs-helios-16p",
                                    "rs-ruby",  "rs-bpearl",   "c16-v3",   "c16-v4",       "c32-v3",    "c32-v4",
                                    "c32w"};

TEST(Registry, EveryIssueModelIsRegisteredOnceInOrder) {
  const auto models = all_models();
  ASSERT_EQ(models.size(), std::size(kIssueModels));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < models.size(); ++i) {
    EXPECT_EQ(models[i]->id, kIssueModels[i]);
    EXPECT_TRUE(seen.insert(std::string(models[i]->id)).second);
    EXPECT_EQ(find_model(kIssueModels[i]), models[i]);
  }
  EXPECT_EQ(find_model("vlp-16"), nullptr);
  EXPECT_EQ(find_model(""), nullptr);
}

TEST(Registry, EveryModelHasADecoderEncoderAndImageGeometry) {
  for (const SensorModel* m : all_models()) {
    SCOPED_TRACE(std::string(m->id));
    EXPECT_GT(m->lasers, 0);
    EXPECT_LE(m->lasers, kMaxLasers);
    EXPECT_EQ(m->nominal.lasers, m->lasers);
    EXPECT_GT(m->data_port, 0);
    EXPECT_GT(m->distance_unit_m, 0.0);
    EXPECT_GT(m->max_range_m, 1.0);
    EXPECT_GT(m->groups_per_packet, 0);
    EXPECT_GT(m->group_period_us, 0.0);
    const int cols = m->columns_at(600.0);
    EXPECT_GT(cols, 100);
    EXPECT_GE(m->columns_at(300.0), cols);  // slower: more groups per turn
    EXPECT_LE(m->columns_at(1200.0), cols);
    auto d = make_decoder(*m, m->nominal, {});
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(&d->model(), m);
    EXPECT_NE(make_encoder(*m, m->nominal, false), nullptr);
    const ImageGeometry g = make_geometry(m->nominal, cols, 2);
    EXPECT_EQ(g.rows, m->lasers);
    for (int r = 1; r < g.rows; ++r) {
      EXPECT_LE(g.row_elevation_deg[static_cast<std::size_t>(r - 1)], g.row_elevation_deg[static_cast<std::size_t>(r)]);
    }
    const CalibrationResult nominal = load_calibration(*m, "");
    EXPECT_TRUE(nominal.ok()) << nominal.error;
  }
}

TEST(Registry, ConfigurationAcceptsExactlyTheRegisteredModels) {
  std::set<std::string> registered;
  for (const SensorModel* m : all_models()) registered.insert(std::string(m->id));
  const auto& known = config::known_models();
  const std::set<std::string> accepted(known.begin(), known.end());
  EXPECT_EQ(accepted, registered);
}

}  // namespace
}  // namespace drivable::drivers
