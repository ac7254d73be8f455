#include "pipeline/runtime/latency_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace drivable::pipeline::runtime {
namespace {

double us(int64_t ns) { return static_cast<double>(ns) / 1000.0; }

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
    } else {
      out += c;
    }
  }
  return out;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string latency_json(const HistogramSnapshot& h) {
  return fmt::format(
      "\"count\": {}, \"min_us\": {:.3f}, \"p50_us\": {:.3f}, \"p90_us\": {:.3f}, \"p99_us\": {:.3f}, "
      "\"p999_us\": {:.3f}, \"max_us\": {:.3f}, \"mean_us\": {:.3f}",
      h.count, us(h.min_ns), us(h.percentile_ns(50)), us(h.percentile_ns(90)), us(h.percentile_ns(99)),
      us(h.percentile_ns(99.9)), us(h.max_ns), h.mean_ns() / 1000.0);
}

std::string table_row(const std::string& name, const HistogramSnapshot& h, const std::string& dropped) {
  return fmt::format("{:<16} {:>9} {:>10.1f} {:>10.1f} {:>10.1f} {:>10.1f} {:>10.1f} {:>10.1f} {:>8}\n", name, h.count,
                     us(h.min_ns), us(h.percentile_ns(50)), us(h.percentile_ns(90)), us(h.percentile_ns(99)),
                     us(h.percentile_ns(99.9)), us(h.max_ns), dropped);
}

std::string header_row(const std::string& title, const std::string& last) {
  return fmt::format("{:<16} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}\n", title, "count", "min", "p50",
                     "p90", "p99", "p99.9", "max", last);
}

}  // namespace

double ChainTimes::preempted_share() const noexcept {
  return scans() == 0 ? 0.0 : static_cast<double>(preempted) / static_cast<double>(scans());
}

std::string format_report_text(const LatencyReport& r) {
  std::string out = header_row("latency (us)", "dropped");
  for (const auto& s : r.stages) out += table_row(s.name, s.histogram, std::to_string(s.dropped));
  out += table_row("end_to_end", r.end_to_end, std::to_string(r.scans_dropped));
  out += fmt::format("scans: {} processed, {} dropped, {} incomplete; output: {} frames, {} datagrams, {} bytes",
                     r.scans_processed, r.scans_dropped, r.scans_incomplete, r.output_frames, r.output_datagrams,
                     r.output_bytes);
  if (r.output_frames > 0) {
    out += fmt::format(" ({:.0f} bytes/frame)", static_cast<double>(r.output_bytes) / static_cast<double>(r.output_frames));
  }
  out += '\n';
  if (!r.drops_by_kind.empty()) {
    out += "drops:";
    for (const auto& [name, n] : r.drops_by_kind) out += fmt::format(" {}={}", name, n);
    out += '\n';
  }
  if (r.stage_cpu.empty() && r.chain.scans() == 0) return out;
  out += header_row("cpu (us)", "preempted");
  for (const auto& s : r.stage_cpu) out += table_row(s.name, s.cpu, std::to_string(s.preempted));
  out += table_row("chain", r.chain.cpu, std::to_string(r.chain.preempted));
  out += header_row("chain wall (us)", "preempted");
  out += table_row("all", r.chain.wall, std::to_string(r.chain.preempted));
  out += table_row("unpreempted", r.chain.wall_unpreempted, "0");
  out += table_row("waited for cpu", r.chain.waited, "");
  out += fmt::format("preempted: {} of {} scans ({:.1f} %); chain wall p99 {:.1f} us, {:.1f} us unpreempted; "
                     "waited for a CPU p99 {:.1f} us\n",
                     r.chain.preempted, r.chain.scans(), 100.0 * r.chain.preempted_share(),
                     us(r.chain.wall.percentile_ns(99)), us(r.chain.wall_unpreempted.percentile_ns(99)),
                     us(r.chain.waited.percentile_ns(99)));
  return out;
}

std::string format_report_json(const LatencyReport& r) {
  std::string out = "{\n  \"end_to_end\": {" + latency_json(r.end_to_end) + "},\n  \"stages\": {";
  for (std::size_t i = 0; i < r.stages.size(); ++i) {
    const auto& s = r.stages[i];
    out += fmt::format("{}\n    \"{}\": {{{}, \"dropped\": {}}}", i == 0 ? "" : ",", json_escape(s.name),
                       latency_json(s.histogram), s.dropped);
  }
  out += r.stages.empty() ? "},\n" : "\n  },\n";
  out += fmt::format("  \"scans\": {{\"processed\": {}, \"dropped\": {}, \"incomplete\": {}}},\n", r.scans_processed,
                     r.scans_dropped, r.scans_incomplete);
  out += fmt::format("  \"output\": {{\"frames\": {}, \"datagrams\": {}, \"bytes\": {}}},\n  \"drops\": {{",
                     r.output_frames, r.output_datagrams, r.output_bytes);
  for (std::size_t i = 0; i < r.drops_by_kind.size(); ++i) {
    out += fmt::format("{}\"{}\": {}", i == 0 ? "" : ", ", json_escape(r.drops_by_kind[i].first), r.drops_by_kind[i].second);
  }
  out += "},\n";
  out += "  \"chain\": {" + latency_json(r.chain.wall) + "},\n";
  out += "  \"chain_unpreempted\": {" + latency_json(r.chain.wall_unpreempted) + "},\n";
  out += "  \"waited\": {" + latency_json(r.chain.waited) + "},\n";
  out += "  \"cpu\": {\n    \"chain\": {" + latency_json(r.chain.cpu) +
         fmt::format(", \"preempted\": {}}},\n    \"stages\": {{", r.chain.preempted);
  for (std::size_t i = 0; i < r.stage_cpu.size(); ++i) {
    const auto& s = r.stage_cpu[i];
    out += fmt::format("{}\n      \"{}\": {{{}, \"preempted\": {}}}", i == 0 ? "" : ",", json_escape(s.name),
                       latency_json(s.cpu), s.preempted);
  }
  out += r.stage_cpu.empty() ? "}\n  },\n" : "\n    }\n  },\n";
  out += fmt::format("  \"preemption\": {{\"scans\": {}, \"preempted\": {}, \"share\": {:.6f}, "
                     "\"unpreempted_chain_p99_us\": {:.3f}, \"waited_p99_us\": {:.3f}}}\n}}\n",
                     r.chain.scans(), r.chain.preempted, r.chain.preempted_share(),
                     us(r.chain.wall_unpreempted.percentile_ns(99)), us(r.chain.waited.percentile_ns(99)));
  return out;
}

namespace {

struct Series {
  std::string name;
  const HistogramSnapshot* histogram;
  std::string colour;
  const char* dash;  // stroke-dasharray; "" = solid
};

// One cumulative-distribution plot whose top edge is at `top`: x = log10(time in us) over [0, 7] (1 us .. 10 s),
// y = cumulative fraction; one curve per non-empty series, a legend entry per series.
std::string svg_panel(double top, const std::string& title, const std::string& axis, const std::vector<Series>& series) {
  constexpr double kLeft = 70, kWidth = 620, kHeight = 330;
  constexpr double kDecades = 7.0;
  const double plot_top = top + 30;
  const auto x_of = [&](double us_value) {
    const double l = std::clamp(std::log10(std::max(us_value, 1.0)), 0.0, kDecades);
    return kLeft + l / kDecades * kWidth;
  };
  const auto y_of = [&](double fraction) { return plot_top + (1.0 - fraction) * kHeight; };

  std::string out = fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"14\">{}</text>\n", kLeft, top + 18, title);
  for (int d = 0; d <= 7; ++d) {
    const double x = kLeft + d / kDecades * kWidth;
    static constexpr const char* kLabels[] = {"1us", "10us", "100us", "1ms", "10ms", "100ms", "1s", "10s"};
    out += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#ddd\"/>"
                       "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
                       x, plot_top, plot_top + kHeight, plot_top + kHeight + 16, kLabels[d]);
  }
  for (int f = 0; f <= 4; ++f) {
    const double y = y_of(f / 4.0);
    out += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#ddd\"/>"
                       "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}%</text>\n",
                       kLeft, y, kLeft + kWidth, kLeft - 6, y + 4, f * 25);
  }
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n", kLeft,
                     plot_top, kWidth, kHeight);
  out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", kLeft + kWidth / 2,
                     plot_top + kHeight + 34, axis);

  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const HistogramSnapshot& h = *s.histogram;
    const std::string dash = *s.dash == '\0' ? "" : fmt::format(" stroke-dasharray=\"{}\"", s.dash);
    const double ly = plot_top + 12 + 18.0 * static_cast<double>(k);
    out += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"2\"{9}/>"
                       "<text x=\"{4}\" y=\"{5:.1f}\">{6} (n={7}, p99 {8:.0f} us)</text>\n",
                       kLeft + kWidth + 10, ly, kLeft + kWidth + 30, s.colour, kLeft + kWidth + 36, ly + 4,
                       xml_escape(s.name), h.count, us(h.percentile_ns(99)), dash);
    if (h.count == 0) continue;
    std::string points = fmt::format("{:.1f},{:.1f}", x_of(us(h.min_ns)), y_of(0.0));
    uint64_t seen = 0;
    for (std::size_t i = 0; i < h.counts.size(); ++i) {
      if (h.counts[i] == 0) continue;
      seen += h.counts[i];
      const double upper_us = us(histogram_bucket_lower(i) + histogram_bucket_width(i));
      points += fmt::format(" {:.1f},{:.1f}", x_of(upper_us),
                            y_of(static_cast<double>(seen) / static_cast<double>(h.count)));
    }
    out += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"2\"{} points=\"{}\"/>\n", s.colour,
                       dash, points);
  }
  return out;
}

}  // namespace

std::string format_report_svg(const LatencyReport& r) {
  constexpr double kPanelHeight = 420, kWidth = 880;
  static constexpr const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                                             "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
  // A row keeps its colour in both plots: the colour of its position among the wall rows.
  const auto colour_of = [&](const std::string& name) -> std::string {
    for (std::size_t k = 0; k < r.stages.size(); ++k) {
      if (r.stages[k].name == name) return kColours[k % std::size(kColours)];
    }
    return "#7f7f7f";
  };
  const bool measured = !r.stage_cpu.empty() || r.chain.scans() > 0;

  std::vector<Series> wall;
  for (const auto& s : r.stages) wall.push_back({s.name, &s.histogram, colour_of(s.name), ""});
  wall.push_back({"end_to_end", &r.end_to_end, "black", ""});
  if (measured) {
    wall.push_back({"chain", &r.chain.wall, "black", "6,3"});
    wall.push_back({"chain, unpreempted", &r.chain.wall_unpreempted, "black", "2,2"});
  }
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" "
      "font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      kWidth, measured ? 2 * kPanelHeight : kPanelHeight);
  out += svg_panel(0, "Latency distribution per stage (cumulative)", "latency", wall);
  if (measured) {
    std::vector<Series> cpu;
    for (const auto& s : r.stage_cpu) cpu.push_back({s.name, &s.cpu, colour_of(s.name), ""});
    cpu.push_back({"chain", &r.chain.cpu, "black", ""});
    out += svg_panel(kPanelHeight, "Thread CPU time per stage (cumulative)", "CPU time", cpu);
  }
  out += "</svg>\n";
  return out;
}

}  // namespace drivable::pipeline::runtime
