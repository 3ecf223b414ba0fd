// The SVG charts: ticks, decimation for drawing, escaping, and what a rendered chart holds.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "furrow/web/svg_chart.hpp"
#include "web/fixtures.hpp"

using namespace furrow::web;
using furrow::testing::count_of;

TEST(Svg, NiceTicksAreRoundAndCoverTheRange) {
  const auto t = nice_ticks(0, 5428, 6);
  ASSERT_GE(t.size(), 4u);
  EXPECT_EQ(t.front(), 0);
  EXPECT_EQ(t[1] - t[0], 1000);
  EXPECT_LE(t.back(), 5428);
  EXPECT_GT(t.back() + 1000, 5428);
  const auto s = nice_ticks(-0.13, 0.42, 5);  // 0.11 a step: rounded up to 0.2
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[1] - s[0], 0.2, 1e-12);
  EXPECT_EQ(s.front(), 0.0);
  EXPECT_NEAR(s.back(), 0.4, 1e-12);
  EXPECT_TRUE(nice_ticks(3, 3).empty());
}

TEST(Svg, DecimationKeepsEveryColumnsExtremesAndBoundsThePointCount) {
  const std::size_t n = 30000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = double(i) * 0.001;
    y[i] = std::sin(double(i) * 0.37);
  }
  y[12345] = 99;   // a spike
  y[23456] = -50;  // a dip
  std::vector<std::size_t> keep;
  decimate_min_max(x, y, 0, x.back(), 800, keep);
  EXPECT_LE(keep.size(), 4u * 800);
  EXPECT_GE(keep.size(), 2u * 800);
  EXPECT_NE(std::find(keep.begin(), keep.end(), 12345u), keep.end());
  EXPECT_NE(std::find(keep.begin(), keep.end(), 23456u), keep.end());
  EXPECT_EQ(keep.front(), 0u);
  EXPECT_EQ(keep.back(), n - 1);
  EXPECT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  // A sub-range: one point either side of it is kept so the line reaches the edges.
  keep.clear();
  decimate_min_max(x, y, 10.0, 20.0, 100, keep);
  EXPECT_LT(x[keep.front()], 10.0);
  EXPECT_GT(x[keep.back()], 20.0);
  EXPECT_LE(keep.size(), 4u * 100 + 2);
}

TEST(Svg, EscapingAndNumbers) {
  EXPECT_EQ(html_escape("<a href=\"x\">'&'</a>"), "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  EXPECT_EQ(fmt(2.345, 1), "2.3");
  EXPECT_EQ(fmt(-0.01, 1), "0.0");
  EXPECT_EQ(fmt(4268, 0), "4268");
}

TEST(Svg, ChartHasAxesLegendCurvesAndNoUrl) {
  SvgChart ch(800, 400);
  ch.id("c1");
  ch.x_label("time / s");
  ch.y_label("draft / N");
  std::vector<double> x(5000), y(5000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.01 * double(i), y[i] = 1000 + 300 * std::sin(0.1 * double(i));
  ch.line("run 1 <a&b>", "#1f77b4", x, y);
  ch.x_band(10, 40, "#1f77b4");
  ch.h_segment(10, 40, 1000, "#1f77b4");
  ch.points("field mean", "#000", {20}, {1000}, {900}, {1100});
  ch.handle(10, "#1f77b4", "data-run=\"1\" data-edge=\"start\"");
  const auto svg = ch.render();
  EXPECT_EQ(svg.rfind("<svg class=\"chart\" id=\"c1\"", 0), 0u) << svg.substr(0, 100);
  EXPECT_NE(svg.find(">time / s</text>"), std::string::npos);
  EXPECT_NE(svg.find(">draft / N</text>"), std::string::npos);
  EXPECT_NE(svg.find("run 1 &lt;a&amp;b&gt;"), std::string::npos);  // the legend, escaped
  EXPECT_EQ(count_of(svg, "<path class=\"curve\""), 1u);
  EXPECT_EQ(count_of(svg, "<rect class=\"window\""), 1u);
  EXPECT_EQ(count_of(svg, "<g class=\"handle\" data-run=\"1\" data-edge=\"start\""), 1u);
  EXPECT_EQ(count_of(svg, "class=\"errorbar\""), 1u);
  EXPECT_EQ(svg.find("http"), std::string::npos);
  // The curve: decimated to at most 4 points per pixel column of the plot (800 - 90 px).
  const auto p = svg.find("<path class=\"curve\"");
  const auto d0 = svg.find(" d=\"", p) + 4;
  const std::string d = svg.substr(d0, svg.find('"', d0) - d0);
  const auto points = count_of(d, "L") + 1;
  EXPECT_GT(points, 700u);
  EXPECT_LE(points, 4u * 710);
  // Tick labels are round numbers of the data's range, with 0 ... 40 s on x.
  EXPECT_NE(svg.find(">40</text>"), std::string::npos);
}

TEST(Svg, LogAxisSpacesDecadesEvenlyAndLabelsPowersOfTen) {
  EXPECT_EQ(log_ticks(1e3, 1e6), (std::vector<double>{1e3, 1e4, 1e5, 1e6}));
  // Within three decades, 2 and 5 times the powers too.
  EXPECT_EQ(log_ticks(1e5, 1e6), (std::vector<double>{1e5, 2e5, 5e5, 1e6}));
  EXPECT_TRUE(log_ticks(0, 10).empty());
  EXPECT_EQ(power_of_ten_label(1e5), "10\u2075");
  EXPECT_EQ(power_of_ten_label(2e5), "2\u00d710\u2075");
  EXPECT_EQ(power_of_ten_label(1e-3), "10\u207b\u00b3");
  SvgChart ch(800, 400);
  ch.x_log(true);
  ch.x_range(1e3, 1e6);
  ch.points("trials", "#7b3294", {1e3, 1e4, 1e5, -1}, {1, 2, 3, 4});  // -1 has no place on a log axis
  ch.points("held out", "#7b3294", {3e4}, {2}, {}, {}, true, true);
  const auto svg = ch.render();
  std::vector<double> cx;
  const std::regex circle(R"re(<circle class="point" cx="([0-9.]+)")re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), circle); it != std::sregex_iterator(); ++it)
    cx.push_back(std::stod((*it)[1].str()));
  ASSERT_EQ(cx.size(), 3u);
  EXPECT_NEAR(cx[1] - cx[0], cx[2] - cx[1], 0.15);
  EXPECT_NEAR(cx[0], 74, 0.05);  // 1e3 on the plot's left edge
  for (const char* t : {">10\u00b3</text>", ">10\u2074</text>", ">10\u2075</text>", ">10\u2076</text>"})
    EXPECT_NE(svg.find(t), std::string::npos) << t;
  // The hollow marker: its colour as the outline, nothing inside.
  EXPECT_EQ(count_of(svg, "<rect class=\"point hollow\""), 1u);
  EXPECT_NE(svg.find("height=\"10\" fill=\"none\" stroke=\"#7b3294\" stroke-width=\"2\"/>"), std::string::npos);
}
