// The live page: the open run as it is logged (its script in assets/live.js).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/text.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web::pages {
}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string live_page(const PageOptions& o) {
  const int w = 960, h = 380;
  const double left = 74, top = 14, pw = w - 16 - left, ph = h - 50 - top;
  std::string s = "<h1>Live draft</h1>\n<div class=\"cards\">"
                  "<div class=\"card\"><div class=\"k\">draft now</div><div class=\"big\"><span id=\"value\">&ndash;</span> N</div></div>"
                  "<div class=\"card\"><div class=\"k\">mean so far (<span id=\"mean-count\">0</span> samples of run "
                  "<span id=\"run\">&ndash;</span> seen here)</div><div class=\"big\"><span id=\"mean\">&ndash;</span> N</div></div>"
                  "<div class=\"card\"><div class=\"k\">frames lost</div><div class=\"big\" id=\"frames-lost\">&ndash;</div></div>"
                  "<div class=\"card\"><div class=\"k\">link</div><div class=\"big\" id=\"link\">&ndash;</div>"
                  "<div class=\"k\"><span id=\"rate\">&ndash;</span> frames/s; stream <span id=\"stream\">connecting</span>, "
                  "<span id=\"events\">0</span> events</div></div></div>\n";
  s += "<svg class=\"chart\" id=\"live-chart\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) + "\" width=\"" +
       std::to_string(w) + "\" height=\"" + std::to_string(h) + "\" role=\"img\" aria-label=\"live draft\" data-plot-left=\"" +
       fmt(left, 1) + "\" data-plot-top=\"" + fmt(top, 1) + "\" data-plot-width=\"" + fmt(pw, 1) + "\" data-plot-height=\"" +
       fmt(ph, 1) + "\">\n<defs><clipPath id=\"clip-live\"><rect x=\"" + fmt(left, 1) + "\" y=\"" + fmt(top, 1) +
       "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) + "\"/></clipPath></defs>\n<rect x=\"" + fmt(left, 1) +
       "\" y=\"" + fmt(top, 1) + "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) +
       "\" fill=\"#fff\" stroke=\"#444\"/>\n<g font-size=\"12\" fill=\"#222\"><g id=\"live-xticks\"></g><g id=\"live-yticks\"></g>"
       "<text x=\"" + fmt(left + pw / 2, 1) + "\" y=\"" + fmt(top + ph + 36, 1) +
       "\" text-anchor=\"middle\">sample time of the run / s (last 20 s)</text><text transform=\"translate(16 " +
       fmt(top + ph / 2, 1) + ") rotate(-90)\" text-anchor=\"middle\">draft / N</text></g>\n"
       "<path id=\"live-path\" class=\"curve\" clip-path=\"url(#clip-live)\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" d=\"\"/>\n</svg>\n";
  s += "<p class=\"note\">Fed by /api/live (decimated to at most 50 events/s); link state and frames lost from /api/status "
       "every second. The mean is over the samples of the open run that reached this page.</p>\n";
  const std::string navs = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                           href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a></nav>\n";
  return page("Live", navs, s, assets::live_js);
}

}  // namespace furrow::web
