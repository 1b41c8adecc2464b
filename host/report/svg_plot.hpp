#pragma once
// Inline SVG line plots for the self-contained HTML report: axes with round-number ticks, one
// polyline per series, a legend. No external fonts, scripts or styles: the markup stands alone
// inside an HTML page (inline <svg> needs no xmlns there).

#include <string>
#include <utility>
#include <vector>

namespace e2egs::host::report {

struct PlotSeries {
  std::string name;
  std::string colour;  // any CSS colour, e.g. "#1f77b4"
  std::vector<std::pair<double, double>> points;
  bool markers = false;  // small circles at the points as well as the line
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 480, height = 320;  // SVG user units (CSS pixels)
  bool log_y = false;  // base-10; points with y <= 0 are left out
  // Same units per pixel on both axes (trajectory views), widening the narrower range.
  bool equal_aspect = false;
  // Series longer than this are thinned to every k-th point (the last one kept) to bound the
  // page size; loss curves of tens of thousands of iterations stay readable.
  size_t max_points = 2000;
};

// Non-finite points are left out. With no point at all the plot says "no data".
std::string svg_line_plot(const std::vector<PlotSeries>& series, const PlotOptions& options);

// Text made safe inside HTML / SVG element content and attribute values.
std::string escape_html(const std::string& text);

}  // namespace e2egs::host::report
