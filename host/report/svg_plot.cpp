#include "host/report/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace e2egs::host::report {
namespace {

constexpr int kLeft = 64, kRight = 16, kTop = 28, kBottom = 44;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
  double span() const { return hi - lo; }
};

// 1, 2 or 5 times a power of ten, giving about `target` intervals over `span`.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

void pad_linear(Range& r) {
  if (r.span() <= 0) {
    const double d = r.lo == 0 ? 1.0 : std::abs(r.lo) * 0.1;
    r.lo -= d;
    r.hi += d;
  } else {
    const double d = 0.05 * r.span();
    r.lo -= d;
    r.hi += d;
  }
}

std::vector<double> linear_ticks(const Range& r) {
  const double step = nice_step(r.span(), 5);
  std::vector<double> ticks;
  for (double k = std::ceil(r.lo / step); k * step <= r.hi + 1e-9 * step; k += 1) ticks.push_back(k * step);
  return ticks;
}

std::string label(double v) {
  if (std::abs(v) < 1e-12) return "0";
  return fmt::format("{:.4g}", v);
}

}  // namespace

std::string escape_html(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string svg_line_plot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  const int pw = o.width - kLeft - kRight, ph = o.height - kTop - kBottom;
  // The points that can be drawn, in plot coordinates (log10 y on a log axis), thinned.
  std::vector<std::vector<std::pair<double, double>>> drawn(series.size());
  Range xr, yr;
  for (size_t s = 0; s < series.size(); ++s) {
    std::vector<std::pair<double, double>> kept;
    for (auto [x, y] : series[s].points) {
      if (!std::isfinite(x) || !std::isfinite(y) || (o.log_y && !(y > 0))) continue;
      kept.emplace_back(x, o.log_y ? std::log10(y) : y);
    }
    if (kept.size() > o.max_points && o.max_points > 1) {
      const size_t k = (kept.size() + o.max_points - 1) / o.max_points;
      std::vector<std::pair<double, double>> thinned;
      for (size_t i = 0; i < kept.size(); i += k) thinned.push_back(kept[i]);
      if (thinned.back() != kept.back()) thinned.push_back(kept.back());
      kept = std::move(thinned);
    }
    for (auto [x, y] : kept) {
      xr.add(x);
      yr.add(y);
    }
    drawn[s] = std::move(kept);
  }

  std::string svg = fmt::format(
      "<svg class=\"plot\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" "
      "font-size=\"11\" role=\"img\">\n<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n"
      "<text x=\"{2}\" y=\"17\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{3}</text>\n"
      "<rect x=\"{4}\" y=\"{5}\" width=\"{6}\" height=\"{7}\" fill=\"none\" stroke=\"#888\"/>\n",
      o.width, o.height, o.width / 2, escape_html(o.title), kLeft, kTop, pw, ph);
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", kLeft + pw / 2, o.height - 8,
                     escape_html(o.x_label));
  svg += fmt::format("<text transform=\"translate(14 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     kTop + ph / 2, escape_html(o.y_label));
  if (xr.empty()) {
    svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#888\">no data</text>\n</svg>\n",
                       kLeft + pw / 2, kTop + ph / 2);
    return svg;
  }

  pad_linear(xr);
  if (o.log_y) {
    // Whole decades, so that at least two power-of-ten ticks show.
    yr.lo = std::floor(yr.lo);
    yr.hi = std::ceil(yr.hi);
    if (yr.hi <= yr.lo) yr.hi = yr.lo + 1;
  } else {
    pad_linear(yr);
  }
  if (o.equal_aspect) {
    const double u = std::max(xr.span() / pw, yr.span() / ph);
    const double xc = 0.5 * (xr.lo + xr.hi), yc = 0.5 * (yr.lo + yr.hi);
    xr = {xc - 0.5 * u * pw, xc + 0.5 * u * pw};
    yr = {yc - 0.5 * u * ph, yc + 0.5 * u * ph};
  }
  auto px = [&](double x) { return kLeft + (x - xr.lo) / xr.span() * pw; };
  auto py = [&](double y) { return kTop + ph - (y - yr.lo) / yr.span() * ph; };

  for (double t : linear_ticks(xr))
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#eee\"/>"
        "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
        px(t), kTop, kTop + ph, kTop + ph + 14, label(t));
  std::vector<double> yticks;
  if (o.log_y) {
    const double step = std::max(1.0, std::ceil(yr.span() / 6));
    for (double d = yr.lo; d <= yr.hi + 1e-9; d += step) yticks.push_back(d);
  } else {
    yticks = linear_ticks(yr);
  }
  for (double t : yticks)
    svg += fmt::format(
        "<line x1=\"{1}\" y1=\"{0:.1f}\" x2=\"{2}\" y2=\"{0:.1f}\" stroke=\"#eee\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
        py(t), kLeft, kLeft + pw, kLeft - 4, py(t) + 4, o.log_y ? fmt::format("1e{:g}", t) : label(t));

  for (size_t s = 0; s < series.size(); ++s) {
    if (drawn[s].empty()) continue;
    std::string points;
    for (auto [x, y] : drawn[s]) points += fmt::format("{:.1f},{:.1f} ", px(x), py(y));
    svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>\n",
                       escape_html(series[s].colour), points);
    if (series[s].markers)
      for (auto [x, y] : drawn[s])
        svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\"/>", px(x), py(y),
                           escape_html(series[s].colour));
  }
  int row = 0;
  for (const PlotSeries& s : series) {
    if (s.name.empty()) continue;
    const int y = kTop + 14 + 14 * row++;
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"{3}\" stroke-width=\"2\"/>"
        "<text x=\"{4}\" y=\"{5}\">{6}</text>\n",
        kLeft + 8, y - 4, kLeft + 24, escape_html(s.colour), kLeft + 28, y, escape_html(s.name));
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace e2egs::host::report
