// The HTML report stands alone: inline SVG and data-URI pictures, no external reference, and it
// is produced whatever parts are missing.

#include "host/io/image_io.hpp"
#include "host/io/png_bytes.hpp"
#include "host/report/report_html.hpp"
#include "host/report/svg_plot.hpp"
#include "tests/expect_input_error.hpp"
#include "tests/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace e2egs::testing {
namespace {

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

size_t count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t at = haystack.find(needle); at != std::string::npos; at = haystack.find(needle, at + 1)) ++n;
  return n;
}

TEST(Base64, Rfc4648Vectors) {
  auto b = [](const std::string& s) { return host::base64_encode(std::vector<uint8_t>(s.begin(), s.end())); };
  EXPECT_EQ(b(""), "");
  EXPECT_EQ(b("f"), "Zg==");
  EXPECT_EQ(b("fo"), "Zm8=");
  EXPECT_EQ(b("foo"), "Zm9v");
  EXPECT_EQ(b("foob"), "Zm9vYg==");
  EXPECT_EQ(b("foobar"), "Zm9vYmFy");
  EXPECT_EQ(host::base64_encode({0xff, 0xfe, 0x00}), "//4A");
}

TEST(Report, FullReportIsSelfContained) {
  TempDir dir;
  host::ReportData r;
  r.title = "tiny <room> & co";
  r.metrics = {{"ATE RMSE", "0.0123"}, {"PSNR (dB)", "25.1"}};
  for (int i = 0; i < 50; ++i) {
    const double s = i / 50.0;
    r.groundtruth.emplace_back(std::cos(6 * s), 0.1 * s, std::sin(6 * s));
    r.estimate.emplace_back(std::cos(6 * s) + 0.01, 0.1 * s, std::sin(6 * s) - 0.01);
    r.ate_over_time.emplace_back(s, 0.014 + 0.001 * std::sin(10 * s));
  }
  host::LossCurve tracking{"tracking", {}}, mapping{"mapping", {}};
  for (int i = 0; i < 5000; ++i) tracking.points.emplace_back(i, 1.0 / (1 + i));
  mapping.points = {{0, 0.5}, {1, 0.0}, {2, -1.0}, {3, 0.25}};  // non-positive losses cannot be drawn on a log scale
  r.losses = {tracking, mapping};
  std::vector<float> pixels(32 * 24);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<float>(i % 32) / 31.0f;
  host::write_image(dir / "gt.png", 32, 24, 1, pixels);
  host::write_image(dir / "gt.exr", 32, 24, 1, pixels);
  r.images.push_back({"t = 0.5 s", {host::encode_png(32, 24, 1, pixels), {}}, {{}, dir / "gt.png"}});
  r.images.push_back({"t = 1.0 s", {{}, dir / "gt.exr"}, {}});

  host::write_report_html(dir / "report.html", r);
  const std::string html = read_text(dir / "report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count(html, "<svg"), 5u);  // top, side, ATE, one per loss curve
  EXPECT_GE(count(html, "<polyline"), 6u);
  EXPECT_EQ(count(html, "data:image/png;base64,"), 3u);  // bytes, PNG file, EXR converted
  EXPECT_NE(html.find("no ground truth"), std::string::npos);
  EXPECT_NE(html.find("tiny &lt;room&gt; &amp; co"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"v\">0.0123</td>"), std::string::npos);
  EXPECT_NE(html.find("1e-4"), std::string::npos);  // log-scale ticks of the tracking loss
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  // The embedded PNG file is the file itself.
  const auto gt_bytes = read_text(dir / "gt.png");
  EXPECT_NE(html.find(host::base64_encode(std::vector<uint8_t>(gt_bytes.begin(), gt_bytes.end()))), std::string::npos);
}

TEST(Report, EmptyInputsStillMakeAPage) {
  TempDir dir;
  host::write_report_html(dir / "empty.html", {});
  const std::string html = read_text(dir / "empty.html");
  EXPECT_GE(count(html, "<svg"), 4u);  // two views, ATE, one empty loss plot
  EXPECT_GE(count(html, "no data"), 4u);
  EXPECT_NE(html.find("no metrics"), std::string::npos);
  EXPECT_NE(html.find("no images"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
  // An estimate without ground truth: only the estimate is drawn.
  host::ReportData r;
  r.estimate = {{0, 0, 0}, {1, 0, 1}, {2, 0, 1.5}};
  const std::string only = host::render_report_html(r);
  EXPECT_NE(only.find("estimate"), std::string::npos);
  EXPECT_EQ(only.find("ground truth</text>"), std::string::npos);
}

TEST(Report, UnreadableImagesAreNamedAndNothingIsWritten) {
  TempDir dir;
  host::ReportData r;
  r.images.push_back({"x", {{}, dir / "missing.png"}, {}});
  expect_error([&] { host::write_report_html(dir / "r.html", r); }, {"missing.png"});
  EXPECT_FALSE(std::filesystem::exists(dir / "r.html"));
}

TEST(SvgPlot, EqualAspectAndThinning) {
  host::report::PlotSeries s{"s", "#000", {}};
  for (int i = 0; i < 10000; ++i) s.points.emplace_back(i, i % 7);
  host::report::PlotOptions o;
  o.max_points = 100;
  const std::string svg = host::report::svg_line_plot({s}, o);
  const size_t begin = svg.find("points=\""), end = svg.find('"', begin + 8);
  EXPECT_LE(count(svg.substr(begin, end - begin), ","), 101u);
  s.points = {{std::nan(""), 1}, {INFINITY, 2}};
  EXPECT_NE(host::report::svg_line_plot({s}, o).find("no data"), std::string::npos);
}

}  // namespace
}  // namespace e2egs::testing
