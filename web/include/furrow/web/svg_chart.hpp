#pragma once
// Charts drawn on the server as inline SVG (no xmlns, so the pages hold no URL at all): axes
// with ticks, labels and units, a legend, lines decimated to the first/min/max/last point of
// each pixel column (drawing only; the numbers are always computed from the full data),
// shaded x-ranges, horizontal segments, points with error bars (filled or hollow), filled
// bands, an optional logarithmic x axis, and optional draggable handles for the depth report's
// steady windows.
#include <optional>
#include <string>
#include <vector>

namespace furrow::web {

// "&<>\"'" escaped, for text and attribute values.
std::string html_escape(const std::string& s);
// A number with `decimals` digits after the point (no exponent, "-0" avoided).
std::string fmt(double v, int decimals);

// Tick positions for [lo, hi]: 1, 2 or 5 times a power of ten, about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// Tick positions for a logarithmic axis over [lo, hi] (lo > 0): the powers of ten, with 2 and
// 5 times them when the range spans fewer than three decades.
std::vector<double> log_ticks(double lo, double hi);
// A tick label of a logarithmic axis: "10⁵", "2×10⁵" (UTF-8 superscripts).
std::string power_of_ten_label(double v);

// Appends to `out` the indices of the points of (x, y) kept for drawing: for each pixel
// column of `columns` spanning [x_lo, x_hi], the first, lowest, highest and last point, in
// their order. Points outside [x_lo, x_hi] are dropped, except one on either side so the line
// reaches the edge.
void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, double x_lo, double x_hi,
                      int columns, std::vector<std::size_t>& out);

class SvgChart {
 public:
  SvgChart(int width_px, int height_px) : width_(width_px), height_(height_px) {}

  void x_label(std::string s) { x_label_ = std::move(s); }
  void y_label(std::string s) { y_label_ = std::move(s); }
  void x_range(double lo, double hi) { x_lo_ = lo, x_hi_ = hi; }  // else from the data
  void y_range(double lo, double hi) { y_lo_ = lo, y_hi_ = hi; }
  void y_from_zero(bool b) { y_zero_ = b; }
  // A log10 x axis (e.g. a strength searched on a log scale); x <= 0 is not drawn.
  void x_log(bool b) { x_log_ = b; }
  void id(std::string s) { id_ = std::move(s); }
  void caption(std::string s) { caption_ = std::move(s); }

  // A curve; `legend` empty keeps it out of the legend.
  void line(std::string legend, std::string colour, std::vector<double> x, std::vector<double> y, double width = 1.2,
            bool dashed = false);
  // A shaded x-range [x0, x1] over the whole plot height.
  void x_band(double x0, double x1, std::string colour, double opacity = 0.12);
  // A horizontal segment at y from x0 to x1 (e.g. a window's mean).
  void h_segment(double x0, double x1, double y, std::string colour, double width = 2.5, bool dashed = false);
  // Points with optional error bars [lo, hi]; a hollow marker is drawn as its outline.
  void points(std::string legend, std::string colour, std::vector<double> x, std::vector<double> y,
              std::vector<double> lo = {}, std::vector<double> hi = {}, bool square = false, bool hollow = false);
  // Extra attributes (already escaped, e.g. data-series="field") on the last line's path, or on
  // each marker of the last points (one string per point, e.g. its data-depth="220").
  void line_attrs(std::string attrs);
  void point_attrs(std::vector<std::string> attrs);
  // A text at (x, y) in data units, moved by (dx, dy) pixels, drawn over the plot and not
  // clipped (y is held inside the plot); `anchor` start, middle or end; `attrs` already escaped.
  void text(double x, double y, std::string s, std::string colour, std::string attrs = "", double dx_px = 0,
            double dy_px = 0, std::string anchor = "start");
  // A filled band between lo(x) and hi(x), drawn under everything else.
  void area(std::string legend, std::string colour, std::vector<double> x, std::vector<double> lo,
            std::vector<double> hi, double opacity = 0.18);
  // A legend entry that draws nothing (e.g. to explain shading).
  void legend_note(std::string legend, std::string colour, bool swatch);
  // A draggable vertical handle at x (class "handle"); `attrs` are extra attributes, already
  // escaped, e.g. data-run="3" data-edge="start". Not drawn when x is off the x range.
  void handle(double x, std::string colour, std::string attrs);

  std::string render() const;

 private:
  struct Line {
    std::string legend, colour;
    std::vector<double> x, y;
    double width;
    bool dashed;
    std::string attrs;
  };
  struct Band {
    double x0, x1;
    std::string colour;
    double opacity;
  };
  struct Seg {
    double x0, x1, y;
    std::string colour;
    double width;
    bool dashed;
  };
  struct Points {
    std::string legend, colour;
    std::vector<double> x, y, lo, hi;
    bool square, hollow;
    std::vector<std::string> attrs;  // per point
  };
  struct Text {
    double x, y;
    std::string text, colour, attrs;
    double dx, dy;
    std::string anchor;
  };
  struct Area {
    std::string legend, colour;
    std::vector<double> x, lo, hi;
    double opacity;
  };
  struct Note {
    std::string legend, colour;
    bool swatch;
  };
  struct Handle {
    double x;
    std::string colour, attrs;
  };
  // The steps of render(): the legend's layout under the plot, the plot's frame and scales from
  // the data, then the axes, the clipped data, the markers and the legend.
  struct LegendLayout;
  struct Frame;
  LegendLayout legend_layout() const;
  Frame frame(double left, double right, double top, double bottom) const;
  void render_axes(std::string& o, const Frame& f) const;
  void render_clipped(std::string& o, const Frame& f) const;
  void render_markers(std::string& o, const Frame& f) const;
  void render_legend(std::string& o, const Frame& f, const LegendLayout& legend) const;

  int width_, height_;
  std::string x_label_, y_label_, id_, caption_;
  std::optional<double> x_lo_, x_hi_, y_lo_, y_hi_;
  bool y_zero_ = false, x_log_ = false;
  std::vector<Line> lines_;
  std::vector<Band> bands_;
  std::vector<Seg> segs_;
  std::vector<Points> points_;
  std::vector<Area> areas_;
  std::vector<Note> notes_;
  std::vector<Handle> handles_;
  std::vector<Text> texts_;
};

// The Mohr circles at a triaxial test's peaks (centre sigma3 + q/2, radius q/2) and, when
// fitted, the Mohr-Coulomb envelopes tau = c + sigma tan(phi), on a chart whose x is the normal
// and y the shear stress in kPa; the x range is set to hold the largest circle. One drawing for
// the soil page and the laboratory's SVG file. Returns the largest sigma1 (kPa).
struct MohrCircle {
  double confining_kpa = 0, peak_deviator_kpa = 0;
  std::string legend, colour;
};
struct MohrEnvelope {
  double cohesion_kpa = 0, friction_angle_deg = 0;
  std::string colour;
  std::string label = "envelope";  // the legend's "envelope: c 24.6 kPa, phi 31.2 deg"
};
double draw_mohr(SvgChart& chart, const std::vector<MohrCircle>& circles, const std::optional<MohrEnvelope>& envelope);
// With several envelopes (the peaks' and the residual one), each dashed, in its colour.
double draw_mohr(SvgChart& chart, const std::vector<MohrCircle>& circles, const std::vector<MohrEnvelope>& envelopes);

}  // namespace furrow::web
