// The report formats: the JSON has every key the issue names (parsed back with yaml-cpp, a JSON superset),
// the text table one row per stage, the SVG one curve per non-empty series.
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "pipeline/runtime/latency_report.h"

namespace drivable::pipeline::runtime {
namespace {

LatencyReport sample_report() {
  LatencyHistogram e2e, ground, road;
  for (int k = 1; k <= 1000; ++k) {
    e2e.record(k * 10'000);  // 10 us .. 10 ms
    ground.record(k * 1'000);
  }
  LatencyReport r;
  r.end_to_end = e2e.snapshot();
  r.stages.push_back({"ground", ground.snapshot(), 3});
  r.stages.push_back({"road \"x\"", road.snapshot(), 0});  // empty, with characters JSON must escape
  r.scans_processed = 1000;
  r.scans_dropped = 3;
  r.scans_incomplete = 2;
  r.output_frames = 1000;
  r.output_datagrams = 4000;
  r.output_bytes = 4'800'000;
  r.drops_by_kind = {{"behind", 3}, {"no_frame", 0}};
  return r;
}

TEST(LatencyReport, JsonHasEveryKey) {
  const auto r = sample_report();
  const YAML::Node j = YAML::Load(format_report_json(r));
  for (const char* k : {"count", "p50_us", "p90_us", "p99_us", "p999_us", "max_us"}) {
    ASSERT_TRUE(j["end_to_end"][k]) << k;
    ASSERT_TRUE(j["stages"]["ground"][k]) << k;
    ASSERT_TRUE(j["stages"]["road \"x\""][k]) << k;
  }
  EXPECT_EQ(j["end_to_end"]["count"].as<uint64_t>(), 1000u);
  EXPECT_NEAR(j["end_to_end"]["p50_us"].as<double>(), 5000.0, 50.0);
  EXPECT_NEAR(j["end_to_end"]["max_us"].as<double>(), 10000.0, 1e-6);
  EXPECT_NEAR(j["stages"]["ground"]["p99_us"].as<double>(), 990.0, 10.0);
  EXPECT_EQ(j["stages"]["ground"]["dropped"].as<uint64_t>(), 3u);
  EXPECT_EQ(j["stages"]["road \"x\""]["count"].as<uint64_t>(), 0u);
  EXPECT_EQ(j["scans"]["processed"].as<uint64_t>(), 1000u);
  EXPECT_EQ(j["scans"]["dropped"].as<uint64_t>(), 3u);
  EXPECT_EQ(j["scans"]["incomplete"].as<uint64_t>(), 2u);
  EXPECT_EQ(j["output"]["frames"].as<uint64_t>(), 1000u);
  EXPECT_EQ(j["output"]["datagrams"].as<uint64_t>(), 4000u);
  EXPECT_EQ(j["output"]["bytes"].as<uint64_t>(), 4'800'000u);
  EXPECT_EQ(j["drops"]["behind"].as<uint64_t>(), 3u);
}

TEST(LatencyReport, TextTableHasARowPerStage) {
  const std::string t = format_report_text(sample_report());
  EXPECT_NE(t.find("p99.9"), std::string::npos);
  EXPECT_NE(t.find("\nground "), std::string::npos);
  EXPECT_NE(t.find("\nend_to_end "), std::string::npos);
  EXPECT_NE(t.find("4800 bytes/frame"), std::string::npos);
  EXPECT_NE(t.find("behind=3"), std::string::npos);
}

TEST(LatencyReport, SvgHasACurvePerNonEmptySeries) {
  const std::string s = format_report_svg(sample_report());
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_NE(s.find("</svg>"), std::string::npos);
  std::size_t curves = 0;
  for (std::size_t p = s.find("<polyline"); p != std::string::npos; p = s.find("<polyline", p + 1)) ++curves;
  EXPECT_EQ(curves, 2u);  // ground and end_to_end; the empty stage has a legend entry only
  EXPECT_NE(s.find("road &quot;x&quot;"), std::string::npos);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
