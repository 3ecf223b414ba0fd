// The live page: the open run as it is logged, back-filled from the store when the page opens
// (its script in assets/live.js; the routes it calls in docs/api.md).
#include <string>

#include "furrow/web/report.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web {

using namespace pages;

namespace {

struct Channel {
  const char *key, *label, *colour;
};
// The order of /api/runs/{id}/samples' columns after t_s, and of the live events' values.
constexpr Channel kChannels[] = {{"top", "top link", "#d62728"},
                                 {"left", "left lower pin", "#2ca02c"},
                                 {"right", "right lower pin", "#9467bd"},
                                 {"draft", "draft", "#1f77b4"},
                                 {"vertical", "vertical force", "#ff7f0e"}};

std::string header_cards() {
  return "<div class=\"cards\" id=\"live-header\">"
         "<div class=\"card\"><div class=\"k\">run <span id=\"run\">&ndash;</span></div>"
         "<div class=\"big\" id=\"run-name\">no run open</div><div class=\"k\">depth set-point <span id=\"run-depth\">&ndash;</span> mm"
         " &middot; repeat <span id=\"run-repeat\">&ndash;</span> &middot; speed <span id=\"run-speed\">&ndash;</span> m/s</div></div>"
         "<div class=\"card\"><div class=\"k\">elapsed since the start</div><div class=\"big\" id=\"elapsed\">&ndash;</div>"
         "<div class=\"k\">tare: <span id=\"tare\">&ndash;</span></div></div>"
         "<div class=\"card\"><div class=\"k\">sample rate (<span id=\"rate-what\">measured</span>)</div>"
         "<div class=\"big\"><span id=\"rate\">&ndash;</span> Hz</div>"
         "<div class=\"k\">frames lost in this run: <span id=\"frames-lost\">&ndash;</span></div></div>"
         "<div class=\"card\"><div class=\"k\">link <span id=\"link-since\"></span></div><div class=\"big\" id=\"link\">&ndash;</div>"
         "<div class=\"k err\" id=\"link-error\"></div></div>"
         "<div class=\"card\"><div class=\"k\">draft now</div><div class=\"big\"><span id=\"value\">&ndash;</span> N</div>"
         "<div class=\"k\">mean of the run's points here <span id=\"mean\">&ndash;</span> N (<span id=\"mean-count\">0</span>)<br>"
         "stream <span id=\"stream\">connecting</span>, <span id=\"events\">0</span> events</div></div></div>\n";
}

// Start and stop through the API (POST /api/runs, /api/runs/{id}/stop): the fields of `furrow
// run start`; the daemon checks them and the page shows its answer, error or not.
std::string run_form() {
  auto field = [](const char* id, const char* label, const char* value, const char* hint) {
    return std::string("<label>") + label + " <input id=\"" + id + "\" type=\"text\" size=\"8\" value=\"" + value +
           "\" placeholder=\"" + hint + "\"></label> ";
  };
  return std::string("<form id=\"run-form\" class=\"run-controls noprint\" autocomplete=\"off\"><fieldset><legend>Run</legend>") +
         field("f-name", "name", "", "DEPTH mm #REPEAT") + field("f-depth", "depth set-point / mm", "", "required") +
         field("f-speed", "speed set-point / (m/s)", "1", "required") + field("f-repeat", "repeat", "1", "1") +
         field("f-tare", "tare window / s", "", "none") + field("f-notes", "notes", "", "") +
         "<button type=\"submit\" id=\"start\">Start run</button> <button type=\"button\" id=\"stop\">Stop run</button>"
         "</fieldset><p id=\"control-status\" class=\"note\" role=\"status\"></p></form>\n";
}

std::string channel_boxes() {
  std::string s = "<p id=\"channels\" class=\"noprint\">Show: ";
  for (const auto& c : kChannels)
    s += std::string("<label><input type=\"checkbox\" data-channel=\"") + c.key + "\" checked><span class=\"swatch\" style=\"background:" +
         c.colour + "\"></span>" + c.label + "</label> ";
  return s + "</p>\n";
}

std::string chart() {
  const int w = 960, h = 400;
  const double left = 74, top = 14, pw = w - 16 - left, ph = h - 50 - top;
  std::string s = "<svg class=\"chart\" id=\"live-chart\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) + "\" width=\"" +
                  std::to_string(w) + "\" height=\"" + std::to_string(h) +
                  "\" role=\"img\" aria-label=\"live link forces, draft and vertical force\" data-plot-left=\"" + fmt(left, 1) +
                  "\" data-plot-top=\"" + fmt(top, 1) + "\" data-plot-width=\"" + fmt(pw, 1) + "\" data-plot-height=\"" +
                  fmt(ph, 1) + "\">\n<defs><clipPath id=\"clip-live\"><rect x=\"" + fmt(left, 1) + "\" y=\"" + fmt(top, 1) +
                  "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) + "\"/></clipPath></defs>\n<rect x=\"" + fmt(left, 1) +
                  "\" y=\"" + fmt(top, 1) + "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) +
                  "\" fill=\"#fff\" stroke=\"#444\"/>\n<g font-size=\"12\" fill=\"#222\"><g id=\"live-xticks\"></g><g id=\"live-yticks\"></g>"
                  "<text id=\"live-xlabel\" x=\"" + fmt(left + pw / 2, 1) + "\" y=\"" + fmt(top + ph + 36, 1) +
                  "\" text-anchor=\"middle\">sample time of the run / s</text><text transform=\"translate(16 " +
                  fmt(top + ph / 2, 1) + ") rotate(-90)\" text-anchor=\"middle\">force / N</text></g>\n";
  for (const auto& c : kChannels)
    s += std::string("<path id=\"trace-") + c.key + "\" class=\"trace\" data-channel=\"" + c.key +
         "\" data-points=\"0\" clip-path=\"url(#clip-live)\" fill=\"none\" stroke=\"" + c.colour + "\" stroke-width=\"1.3\" d=\"\"/>\n";
  return s + "</svg>\n";
}

}  // namespace

std::string live_page(const PageOptions& o) {
  std::string s = "<h1>Live run</h1>\n" + header_cards() + run_form() + channel_boxes() + chart();
  s += "<p class=\"note\" id=\"backfill\">Waiting for the live stream.</p>\n"
       "<p class=\"note\">The open run from its first sample: the samples already logged come from the database when the "
       "page opens (/api/runs/{id}/samples, every k-th of a long run), then each event of /api/live (at most 50 a "
       "second). Between runs, the last 20 s of the stream, without a tare. Header and link from /api/status every second; "
       "the sample rate is the open run's samples counted over the last seconds.</p>\n";
  const std::string navs = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                           href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a></nav>\n";
  return page("Live", navs, s, assets::live_js);
}

}  // namespace furrow::web
