#include "furrow/web/svg_chart.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>

namespace furrow::web {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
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

namespace {
void append_num(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += '0';
    return;
  }
  std::array<char, 64> buf;
  auto [p, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) {
    out += '0';
    return;
  }
  std::string_view sv(buf.data(), static_cast<std::size_t>(p - buf.data()));
  // "-0", "-0.0": no sign.
  if (sv.size() > 1 && sv[0] == '-' && sv.find_first_not_of("-0.") == std::string_view::npos) sv.remove_prefix(1);
  out += sv;
}
}  // namespace

std::string fmt(double v, int decimals) {
  std::string s;
  append_num(s, v, decimals);
  return s;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return out;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double v = first; v <= hi + step * 1e-9 && out.size() < 100; v += step) out.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  return out;
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> out;
  if (!(lo > 0) || !(hi > lo) || !std::isfinite(hi)) return out;
  const int e0 = static_cast<int>(std::floor(std::log10(lo))), e1 = static_cast<int>(std::ceil(std::log10(hi)));
  // Within three decades the powers alone would leave one or two ticks.
  const bool fine = std::log10(hi / lo) < 3;
  for (int e = e0; e <= e1 && out.size() < 100; ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      if (!fine && m != 1.0) continue;
      const double v = m * std::pow(10.0, e);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push_back(v);
    }
  return out;
}

std::string power_of_ten_label(double v) {
  if (!(v > 0) || !std::isfinite(v)) return fmt(v, 0);
  int e = static_cast<int>(std::floor(std::log10(v) + 1e-9));
  double m = std::round(v / std::pow(10.0, e) * 10) / 10;
  if (m >= 10) m /= 10, ++e;
  static const char* const digits[10] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                         "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  std::string exp = e < 0 ? "\u207b" : "";
  for (char c : std::to_string(std::abs(e))) exp += digits[c - '0'];
  return (m == 1 ? std::string() : fmt(m, m == std::floor(m) ? 0 : 1) + "\u00d7") + "10" + exp;
}

void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, double x_lo, double x_hi, int columns,
                      std::vector<std::size_t>& out) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n == 0 || !(x_hi > x_lo) || columns <= 0) return;
  const double scale = columns / (x_hi - x_lo);
  long col = std::numeric_limits<long>::min();
  std::size_t first = 0, lo = 0, hi = 0, last = 0;
  bool have = false;
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  std::size_t before = none;
  bool after_done = false;
  auto flush = [&] {
    if (!have) return;
    std::array<std::size_t, 4> k{first, lo, hi, last};
    std::sort(k.begin(), k.end());
    for (std::size_t i = 0; i < 4; ++i)
      if (i == 0 || k[i] != k[i - 1]) out.push_back(k[i]);
    have = false;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    if (x[i] < x_lo) {
      before = i;
      continue;
    }
    if (x[i] > x_hi) {
      if (!after_done) {
        flush();
        out.push_back(i);
        after_done = true;
      }
      continue;
    }
    if (before != none) {
      out.push_back(before);
      before = none;
    }
    const long c = std::min(static_cast<long>((x[i] - x_lo) * scale), static_cast<long>(columns - 1));
    if (c != col || !have) {
      flush();
      col = c;
      first = lo = hi = last = i;
      have = true;
      continue;
    }
    if (y[i] < y[lo]) lo = i;
    if (y[i] > y[hi]) hi = i;
    last = i;
  }
  flush();
}

void SvgChart::line(std::string legend, std::string colour, std::vector<double> x, std::vector<double> y, double width,
                    bool dashed) {
  lines_.push_back({std::move(legend), std::move(colour), std::move(x), std::move(y), width, dashed});
}
void SvgChart::x_band(double x0, double x1, std::string colour, double opacity) {
  bands_.push_back({x0, x1, std::move(colour), opacity});
}
void SvgChart::h_segment(double x0, double x1, double y, std::string colour, double width, bool dashed) {
  segs_.push_back({x0, x1, y, std::move(colour), width, dashed});
}
void SvgChart::points(std::string legend, std::string colour, std::vector<double> x, std::vector<double> y,
                      std::vector<double> lo, std::vector<double> hi, bool square, bool hollow) {
  points_.push_back(
      {std::move(legend), std::move(colour), std::move(x), std::move(y), std::move(lo), std::move(hi), square, hollow});
}
void SvgChart::area(std::string legend, std::string colour, std::vector<double> x, std::vector<double> lo,
                    std::vector<double> hi, double opacity) {
  areas_.push_back({std::move(legend), std::move(colour), std::move(x), std::move(lo), std::move(hi), opacity});
}
void SvgChart::legend_note(std::string legend, std::string colour, bool swatch) {
  notes_.push_back({std::move(legend), std::move(colour), swatch});
}
void SvgChart::line_attrs(std::string attrs) {
  if (!lines_.empty()) lines_.back().attrs = std::move(attrs);
}
void SvgChart::point_attrs(std::vector<std::string> attrs) {
  if (!points_.empty()) points_.back().attrs = std::move(attrs);
}
void SvgChart::text(double x, double y, std::string s, std::string colour, std::string attrs, double dx_px, double dy_px,
                    std::string anchor) {
  texts_.push_back({x, y, std::move(s), std::move(colour), std::move(attrs), dx_px, dy_px, std::move(anchor)});
}
void SvgChart::handle(double x, std::string colour, std::string attrs) {
  handles_.push_back({x, std::move(colour), std::move(attrs)});
}

namespace {
struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(hi >= lo); }
};

// Legend entries: what they look like and their text.
struct LegendItem {
  enum Kind { line, dashed, point, square, hollow_point, hollow_square, swatch } kind;
  std::string colour, text;
};
double text_width(const std::string& s) { return 6.6 * static_cast<double>(s.size()); }
}  // namespace

struct SvgChart::LegendLayout {
  std::vector<LegendItem> items;
  std::vector<std::pair<double, int>> pos;  // x, row
  int rows = 0;
};

// The plot area in pixels and the axes' limits; positions are linear in tx(x): x itself, or its log10.
struct SvgChart::Frame {
  double left = 0, right = 0, top = 0, bottom = 0, pw = 0, ph = 0;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, txlo = 0, txhi = 0;
  bool log = false;
  std::string cid;  // the clip path's id
  double tx(double x) const { return log ? (x > 0 ? std::log10(x) : -std::numeric_limits<double>::infinity()) : x; }
  double px(double x) const { return left + (tx(x) - txlo) / (txhi - txlo) * pw; }
  double py(double y) const { return bottom - (y - ylo) / (yhi - ylo) * ph; }
};

SvgChart::LegendLayout SvgChart::legend_layout() const {
  // The legend, laid out in rows under the x-axis label.
  LegendLayout l;
  auto& items = l.items;
  for (const auto& a : areas_)
    if (!a.legend.empty()) items.push_back({LegendItem::swatch, a.colour, a.legend});
  for (const auto& ln : lines_)
    if (!ln.legend.empty()) items.push_back({ln.dashed ? LegendItem::dashed : LegendItem::line, ln.colour, ln.legend});
  for (const auto& p : points_)
    if (!p.legend.empty())
      items.push_back({p.square ? (p.hollow ? LegendItem::hollow_square : LegendItem::square)
                                : (p.hollow ? LegendItem::hollow_point : LegendItem::point),
                       p.colour, p.legend});
  for (const auto& n : notes_) items.push_back({n.swatch ? LegendItem::swatch : LegendItem::line, n.colour, n.legend});
  const double left = 74, right = width_ - 16.0;
  double x = left;
  int row = 0;
  for (const auto& it : items) {
    const double w = 30 + text_width(it.text) + 18;
    if (x + w > right && x > left) {
      x = left;
      ++row;
    }
    l.pos.emplace_back(x, row);
    x += w;
  }
  l.rows = items.empty() ? 0 : l.pos.back().second + 1;
  return l;
}

SvgChart::Frame SvgChart::frame(double left, double right, double top, double bottom) const {
  Frame f;
  f.left = left, f.right = right, f.top = top, f.bottom = bottom, f.log = x_log_;
  f.pw = std::max(10.0, right - left), f.ph = std::max(10.0, bottom - top);
  Range xr, yr;
  // On a log axis only positive x has a place.
  auto add_x = [&](double v) {
    if (!x_log_ || v > 0) xr.add(v);
  };
  for (const auto& l : lines_) {
    for (double v : l.x) add_x(v);
    for (double v : l.y) yr.add(v);
  }
  for (const auto& b : bands_) add_x(b.x0), add_x(b.x1);
  for (const auto& sg : segs_) add_x(sg.x0), add_x(sg.x1), yr.add(sg.y);
  for (const auto& p : points_) {
    for (double v : p.x) add_x(v);
    for (double v : p.y) yr.add(v);
    for (double v : p.lo) yr.add(v);
    for (double v : p.hi) yr.add(v);
  }
  for (const auto& a : areas_) {
    for (double v : a.x) add_x(v);
    for (double v : a.lo) yr.add(v);
    for (double v : a.hi) yr.add(v);
  }
  for (const auto& h : handles_) add_x(h.x);
  if (xr.empty()) xr.lo = x_log_ ? 1 : 0, xr.hi = x_log_ ? 10 : 1;
  if (yr.empty()) yr.lo = 0, yr.hi = 1;
  double xlo = x_lo_.value_or(xr.lo), xhi = x_hi_.value_or(xr.hi);
  if (x_log_) {
    if (!(xlo > 0)) xlo = xr.lo > 0 ? xr.lo : 1;
    if (!(xhi > xlo)) xlo /= 2, xhi = 4 * xlo;
  } else if (!(xhi > xlo)) {
    xlo -= 0.5, xhi += 0.5;
  }
  double ylo = y_lo_.value_or(yr.lo), yhi = y_hi_.value_or(yr.hi);
  if (y_zero_ && !y_lo_) ylo = std::min(0.0, ylo);
  if (!(yhi > ylo)) ylo -= 1, yhi += 1;
  if (!y_lo_ || !y_hi_) {
    const double pad = 0.05 * (yhi - ylo);
    if (!y_hi_) yhi += pad;
    if (!y_lo_ && !(y_zero_ && ylo == 0)) ylo -= pad;
    const auto t = nice_ticks(ylo, yhi, 6);
    if (t.size() >= 2) {
      const double step = t[1] - t[0];
      if (!y_lo_) ylo = std::floor(ylo / step + 1e-9) * step;
      if (!y_hi_) yhi = std::ceil(yhi / step - 1e-9) * step;
    }
  }
  f.xlo = xlo, f.xhi = xhi, f.ylo = ylo, f.yhi = yhi;
  f.txlo = f.tx(xlo), f.txhi = f.tx(xhi);
  f.cid = "clip-" + (id_.empty() ? std::string("chart") : id_);
  return f;
}

std::string SvgChart::render() const {
  const LegendLayout legend = legend_layout();
  const double left = 74, right = width_ - 16.0, top = 14;
  const Frame f = frame(left, right, top, height_ - 44.0 - 18.0 * legend.rows);
  std::string o;
  o.reserve(64 * 1024);
  o += "<svg class=\"chart\"";
  if (!id_.empty()) o += " id=\"" + html_escape(id_) + "\"";
  o += " viewBox=\"0 0 " + std::to_string(width_) + " " + std::to_string(height_) + "\" width=\"" +
       std::to_string(width_) + "\" height=\"" + std::to_string(height_) + "\" role=\"img\"";
  if (!caption_.empty()) o += " aria-label=\"" + html_escape(caption_) + "\"";
  o += " data-x-lo=\"" + fmt(f.xlo, 6) + "\" data-x-hi=\"" + fmt(f.xhi, 6) + "\" data-plot-left=\"" + fmt(left, 1) +
       "\" data-plot-width=\"" + fmt(f.pw, 1) + "\" data-plot-top=\"" + fmt(top, 1) + "\" data-plot-height=\"" +
       fmt(f.ph, 1) + "\">\n";
  if (!caption_.empty()) o += "<title>" + html_escape(caption_) + "</title>\n";
  o += "<defs><clipPath id=\"" + f.cid + "\"><rect x=\"" + fmt(left, 1) + "\" y=\"" + fmt(top, 1) + "\" width=\"" +
       fmt(f.pw, 1) + "\" height=\"" + fmt(f.ph, 1) + "\"/></clipPath></defs>\n";
  o += "<rect x=\"" + fmt(left, 1) + "\" y=\"" + fmt(top, 1) + "\" width=\"" + fmt(f.pw, 1) + "\" height=\"" + fmt(f.ph, 1) +
       "\" fill=\"#fff\" stroke=\"#444\"/>\n";
  render_axes(o, f);
  render_clipped(o, f);
  render_markers(o, f);
  render_legend(o, f, legend);
  o += "</g>\n</svg>\n";
  return o;
}

void SvgChart::render_axes(std::string& o, const Frame& fr) const {
  const double left = fr.left, right = fr.right, top = fr.top, bottom = fr.bottom, pw = fr.pw, ph = fr.ph;
  const double xlo = fr.xlo, xhi = fr.xhi, ylo = fr.ylo, yhi = fr.yhi;
  auto px = [&](double x) { return fr.px(x); };
  auto py = [&](double y) { return fr.py(y); };
  // Grid and ticks.
  o += "<g class=\"axes\" font-size=\"12\" fill=\"#222\">\n";
  for (double t : x_log_ ? log_ticks(xlo, xhi) : nice_ticks(xlo, xhi, 8)) {
    const double x = px(t);
    o += "<line x1=\"" + fmt(x, 1) + "\" y1=\"" + fmt(top, 1) + "\" x2=\"" + fmt(x, 1) + "\" y2=\"" + fmt(bottom, 1) +
         "\" stroke=\"#e4e4e4\"/>";
    o += "<line x1=\"" + fmt(x, 1) + "\" y1=\"" + fmt(bottom, 1) + "\" x2=\"" + fmt(x, 1) + "\" y2=\"" +
         fmt(bottom + 5, 1) + "\" stroke=\"#444\"/>";
    const double span = xhi - xlo;
    o += "<text x=\"" + fmt(x, 1) + "\" y=\"" + fmt(bottom + 18, 1) + "\" text-anchor=\"middle\">" +
         (x_log_ ? power_of_ten_label(t) : fmt(t, span < 2 ? 2 : span < 20 ? 1 : 0)) + "</text>\n";
  }
  for (double t : nice_ticks(ylo, yhi, 6)) {
    const double y = py(t);
    o += "<line x1=\"" + fmt(left, 1) + "\" y1=\"" + fmt(y, 1) + "\" x2=\"" + fmt(right, 1) + "\" y2=\"" + fmt(y, 1) +
         "\" stroke=\"#e4e4e4\"/>";
    o += "<line x1=\"" + fmt(left - 5, 1) + "\" y1=\"" + fmt(y, 1) + "\" x2=\"" + fmt(left, 1) + "\" y2=\"" + fmt(y, 1) +
         "\" stroke=\"#444\"/>";
    const double span = yhi - ylo;
    o += "<text x=\"" + fmt(left - 8, 1) + "\" y=\"" + fmt(y + 4, 1) + "\" text-anchor=\"end\">" +
         fmt(t, span < 2 ? 2 : span < 20 ? 1 : 0) + "</text>\n";
  }
  o += "<text x=\"" + fmt(left + pw / 2, 1) + "\" y=\"" + fmt(bottom + 36, 1) + "\" text-anchor=\"middle\">" +
       html_escape(x_label_) + "</text>\n";
  o += "<text transform=\"translate(16 " + fmt(top + ph / 2, 1) + ") rotate(-90)\" text-anchor=\"middle\">" +
       html_escape(y_label_) + "</text>\n";
  o += "</g>\n";

}

void SvgChart::render_clipped(std::string& o, const Frame& fr) const {
  const double top = fr.top, pw = fr.pw, ph = fr.ph, txlo = fr.txlo, txhi = fr.txhi;
  const std::string& cid = fr.cid;
  auto tx = [&](double x) { return fr.tx(x); };
  auto px = [&](double x) { return fr.px(x); };
  auto py = [&](double y) { return fr.py(y); };
  o += "<g clip-path=\"url(#" + cid + ")\">\n";
  for (const auto& a : areas_) {
    const std::size_t n = std::min({a.x.size(), a.lo.size(), a.hi.size()});
    if (n < 2) continue;
    o += "<path class=\"area\" fill=\"" + html_escape(a.colour) + "\" fill-opacity=\"" + fmt(a.opacity, 2) +
         "\" stroke=\"none\" d=\"";
    for (std::size_t i = 0; i < n; ++i) {
      o += i == 0 ? 'M' : 'L';
      append_num(o, px(a.x[i]), 1), o += ',', append_num(o, py(a.hi[i]), 1);
    }
    for (std::size_t i = n; i-- > 0;) {
      o += 'L';
      append_num(o, px(a.x[i]), 1), o += ',', append_num(o, py(a.lo[i]), 1);
    }
    o += "Z\"/>\n";
  }
  for (const auto& b : bands_) {
    const double x0 = px(std::min(b.x0, b.x1)), x1 = px(std::max(b.x0, b.x1));
    o += "<rect class=\"window\" x=\"" + fmt(x0, 1) + "\" y=\"" + fmt(top, 1) + "\" width=\"" + fmt(x1 - x0, 1) +
         "\" height=\"" + fmt(ph, 1) + "\" fill=\"" + html_escape(b.colour) + "\" fill-opacity=\"" + fmt(b.opacity, 2) +
         "\"/>\n";
  }
  std::vector<std::size_t> keep;
  std::vector<double> lx;
  for (const auto& l : lines_) {
    keep.clear();
    // Pixel columns are even in tx(x), so a log axis decimates the logs.
    if (x_log_) {
      lx.resize(l.x.size());
      std::transform(l.x.begin(), l.x.end(), lx.begin(), tx);
    }
    decimate_min_max(x_log_ ? lx : l.x, l.y, txlo, txhi, static_cast<int>(pw), keep);
    if (keep.empty()) continue;
    o += "<path class=\"curve\" fill=\"none\" stroke=\"" + html_escape(l.colour) + "\" stroke-width=\"" +
         fmt(l.width, 1) + "\" stroke-linejoin=\"round\"";
    if (l.dashed) o += " stroke-dasharray=\"6 4\"";
    if (!l.attrs.empty()) o += " " + l.attrs;
    o += " d=\"";
    bool firstpt = true;
    for (std::size_t i : keep) {
      o += firstpt ? 'M' : 'L';
      firstpt = false;
      append_num(o, px(l.x[i]), 1);
      o += ',';
      append_num(o, py(l.y[i]), 1);
    }
    o += "\"/>\n";
  }
  for (const auto& s : segs_) {
    o += "<line class=\"mean\" x1=\"" + fmt(px(s.x0), 1) + "\" y1=\"" + fmt(py(s.y), 1) + "\" x2=\"" + fmt(px(s.x1), 1) +
         "\" y2=\"" + fmt(py(s.y), 1) + "\" stroke=\"" + html_escape(s.colour) + "\" stroke-width=\"" + fmt(s.width, 1) +
         "\"" + (s.dashed ? " stroke-dasharray=\"8 4\"" : "") + "/>\n";
  }
  o += "</g>\n";
}

void SvgChart::render_markers(std::string& o, const Frame& fr) const {
  const double top = fr.top, bottom = fr.bottom, ph = fr.ph;
  auto px = [&](double x) { return fr.px(x); };
  auto py = [&](double y) { return fr.py(y); };
  for (const auto& p : points_) {
    const std::size_t n = std::min(p.x.size(), p.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (x_log_ && !(p.x[i] > 0)) continue;
      const double x = px(p.x[i]), y = py(p.y[i]);
      // A bar of no length (a point without a spread in a series with some) is not drawn.
      if (i < p.lo.size() && i < p.hi.size() && p.lo[i] != p.hi[i]) {
        const double y0 = py(p.lo[i]), y1 = py(p.hi[i]);
        o += "<path class=\"errorbar\" stroke=\"" + html_escape(p.colour) + "\" stroke-width=\"1.5\" fill=\"none\" d=\"M" +
             fmt(x, 1) + "," + fmt(y0, 1) + "L" + fmt(x, 1) + "," + fmt(y1, 1) + "M" + fmt(x - 6, 1) + "," + fmt(y0, 1) +
             "L" + fmt(x + 6, 1) + "," + fmt(y0, 1) + "M" + fmt(x - 6, 1) + "," + fmt(y1, 1) + "L" + fmt(x + 6, 1) + "," +
             fmt(y1, 1) + "\"/>";
      }
      // A hollow marker: its outline only, so what lies under it still shows.
      const std::string cls = std::string(p.hollow ? "point hollow" : "point") + "\"" +
                              (i < p.attrs.size() && !p.attrs[i].empty() ? " " + p.attrs[i] : std::string());
      const std::string paint = p.hollow ? " fill=\"none\" stroke=\"" + html_escape(p.colour) + "\" stroke-width=\"2\""
                                         : " fill=\"" + html_escape(p.colour) + "\"";
      if (p.square)
        o += "<rect class=\"" + cls + " x=\"" + fmt(x - 5, 1) + "\" y=\"" + fmt(y - 5, 1) + "\" width=\"10\" height=\"10\"" +
             paint + "/>\n";
      else
        o += "<circle class=\"" + cls + " cx=\"" + fmt(x, 1) + "\" cy=\"" + fmt(y, 1) + "\" r=\"5\"" + paint + "/>\n";
    }
  }
  for (const auto& h : handles_) {
    if (h.x < fr.xlo || h.x > fr.xhi) continue;  // a window's edge off the x range shown has no handle
    const double x = px(h.x);
    o += "<g class=\"handle\" " + h.attrs + " transform=\"translate(" + fmt(x, 1) + " 0)\" style=\"cursor:ew-resize\">";
    o += "<line x1=\"0\" y1=\"" + fmt(top, 1) + "\" x2=\"0\" y2=\"" + fmt(bottom, 1) + "\" stroke=\"" +
         html_escape(h.colour) + "\" stroke-width=\"1.5\" stroke-dasharray=\"3 3\"/>";
    o += "<rect x=\"-5\" y=\"" + fmt(top, 1) + "\" width=\"10\" height=\"18\" rx=\"2\" fill=\"" + html_escape(h.colour) +
         "\"/>";
    o += "<rect x=\"-8\" y=\"" + fmt(top, 1) + "\" width=\"16\" height=\"" + fmt(ph, 1) + "\" fill=\"transparent\"/>";
    o += "</g>\n";
  }
  for (const auto& t : texts_) {
    const double y = std::clamp(py(t.y), top, bottom);
    o += "<text x=\"" + fmt(px(t.x) + t.dx, 1) + "\" y=\"" + fmt(y + t.dy, 1) + "\" font-size=\"12\" fill=\"" +
         html_escape(t.colour) + "\" text-anchor=\"" + html_escape(t.anchor) + "\"" + (t.attrs.empty() ? "" : " " + t.attrs) + ">" +
         html_escape(t.text) + "</text>\n";
  }
}

void SvgChart::render_legend(std::string& o, const Frame& fr, const LegendLayout& legend) const {
  const double bottom = fr.bottom;
  const auto& items = legend.items;
  const auto& pos = legend.pos;
  // Legend.
  o += "<g class=\"legend\" font-size=\"12\" fill=\"#222\">\n";
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto& it = items[i];
    const double x = pos[i].first, y = bottom + 50 + 18.0 * pos[i].second;
    const std::string c = html_escape(it.colour);
    switch (it.kind) {
      case LegendItem::line:
      case LegendItem::dashed:
        o += "<line x1=\"" + fmt(x, 1) + "\" y1=\"" + fmt(y - 4, 1) + "\" x2=\"" + fmt(x + 24, 1) + "\" y2=\"" +
             fmt(y - 4, 1) + "\" stroke=\"" + c + "\" stroke-width=\"2.5\"" +
             (it.kind == LegendItem::dashed ? " stroke-dasharray=\"6 4\"" : "") + "/>";
        break;
      case LegendItem::point:
        o += "<circle cx=\"" + fmt(x + 12, 1) + "\" cy=\"" + fmt(y - 4, 1) + "\" r=\"5\" fill=\"" + c + "\"/>";
        break;
      case LegendItem::square:
        o += "<rect x=\"" + fmt(x + 7, 1) + "\" y=\"" + fmt(y - 9, 1) + "\" width=\"10\" height=\"10\" fill=\"" + c + "\"/>";
        break;
      case LegendItem::hollow_point:
        o += "<circle cx=\"" + fmt(x + 12, 1) + "\" cy=\"" + fmt(y - 4, 1) + "\" r=\"5\" fill=\"#fff\" stroke=\"" + c +
             "\" stroke-width=\"2\"/>";
        break;
      case LegendItem::hollow_square:
        o += "<rect x=\"" + fmt(x + 7, 1) + "\" y=\"" + fmt(y - 9, 1) + "\" width=\"10\" height=\"10\" fill=\"#fff\" stroke=\"" +
             c + "\" stroke-width=\"2\"/>";
        break;
      case LegendItem::swatch:
        o += "<rect x=\"" + fmt(x, 1) + "\" y=\"" + fmt(y - 10, 1) + "\" width=\"24\" height=\"12\" fill=\"" + c +
             "\" fill-opacity=\"0.3\" stroke=\"" + c + "\"/>";
        break;
    }
    o += "<text x=\"" + fmt(x + 30, 1) + "\" y=\"" + fmt(y, 1) + "\">" + html_escape(it.text) + "</text>\n";
  }
}

double draw_mohr(SvgChart& chart, const std::vector<MohrCircle>& circles, const std::optional<MohrEnvelope>& envelope) {
  return draw_mohr(chart, circles, envelope ? std::vector<MohrEnvelope>{*envelope} : std::vector<MohrEnvelope>{});
}

double draw_mohr(SvgChart& chart, const std::vector<MohrCircle>& circles, const std::vector<MohrEnvelope>& envelopes) {
  constexpr double pi = 3.14159265358979323846;
  double s1_max = 0;
  for (const auto& c : circles) {
    const double centre = c.confining_kpa + 0.5 * c.peak_deviator_kpa, radius = 0.5 * c.peak_deviator_kpa;
    std::vector<double> cx, cy;
    for (int i = 0; i <= 90; ++i) {
      const double a = pi * i / 90.0;
      cx.push_back(centre - radius * std::cos(a));
      cy.push_back(radius * std::sin(a));
    }
    chart.line(c.legend, c.colour, cx, cy, 1.2);
    s1_max = std::max(s1_max, c.confining_kpa + c.peak_deviator_kpa);
  }
  if (!(s1_max > 0)) s1_max = 100;
  for (const auto& e : envelopes) {
    const double tn = std::tan(e.friction_angle_deg * pi / 180);
    chart.line(e.label + ": c " + fmt(e.cohesion_kpa, 1) + " kPa, phi " + fmt(e.friction_angle_deg, 1) + " deg", e.colour,
               {0, s1_max}, {e.cohesion_kpa, e.cohesion_kpa + tn * s1_max}, 1.6, true);
  }
  chart.x_range(0, s1_max * 1.05);
  return s1_max;
}

}  // namespace furrow::web
