// The summary and depth pages in a real browser (Debian's chromium, headless) at the demo's
// figures: the field means 2834, 4268 and 5428 N, the calibrated soil's 3670, 4409 and 4844 N (two
// replicas each; trained at 220 mm) and a tine theory of c 107.4 kPa, phi 23.6 deg that reaches
// about 15 kN at 260 mm. The summary's chart keeps each field point and its simulated point apart
// on a scale the tine line does not set, with the signed error beside each; the depth chart's
// default x range holds the simulated pass in full, the full runs a link away, and the table's
// windows are where the chart's handles are. Screenshots go to <build>/test-artifacts/web/browser/.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "furrow/web/http_client.hpp"
#include "furrow/web/report_text.hpp"
#include "furrow/web/svg_chart.hpp"
#include "support/chromium.hpp"
#include "support/daemon.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"
#include "web/fixtures.hpp"

using namespace furrow;
using namespace furrow::testing;
using nlohmann::json;

namespace {

// The demo's study: two runs at each depth, a soil model trained at 220 mm, its two-replica
// passes at every depth, and its triaxial record (the tine theory's c and phi).
void add_demo_study(store::RunStore& st, const std::string& dir) {
  const double depth[] = {180, 220, 260}, field[] = {2834, 4268, 5428};
  const std::vector<std::vector<double>> sim = {{3640, 3700}, {4380, 4438}, {4814, 4874}};
  std::vector<std::int64_t> runs;
  for (int k = 0; k < 3; ++k)
    for (int rep = 1; rep <= 2; ++rep) {
      FieldCurveSpec f;
      f.depth_mm = depth[k];
      f.repeat = rep;
      f.mean_n = field[k] + (rep == 1 ? -60 : 60);
      f.peak_to_peak_n = 2000 * field[k] / 4268;
      f.duration_s = 16;
      f.seed = static_cast<unsigned>(10 * k + rep);
      runs.push_back(add_field_run(st, f));
    }
  auto model = make_soil_model(220, field[1], {runs[2], runs[3]});
  store::SoilModels(st.db()).add(model);
  for (int k = 0; k < 3; ++k) {
    SimCurveSpec sc;
    sc.depth_mm = depth[k];
    add_done_replica_job(st, sc, sim[k], dir, model.name);
  }
  store::SoilTests(st.db()).add(make_triaxial_record(model.name, 107.4, 23.6));
}

std::filesystem::path artifacts() { return std::filesystem::path(FURROW_ARTIFACT_DIR) / "browser"; }

}  // namespace

TEST(Browser, SummaryAndDepthPagesCompareFieldAndSimulation) {
  const std::string exe = find_chromium();
  if (exe.empty()) {
    if (std::getenv("FURROW_NO_BROWSER")) GTEST_SKIP() << "no chromium, and FURROW_NO_BROWSER is set";
    FAIL() << "chromium is not installed: bash scripts/setup.sh browser";
  }
  TempDir dir;
  {
    store::RunStore st(dir.file("p.db"));
    add_demo_study(st, dir.path().string());
  }
  const auto port = free_tcp_port();
  Daemon d(furrow_exe(), {"--source", "tcp-listen://127.0.0.1:" + std::to_string(port), "--db", dir.file("p.db"),
                          "--journal-dir", dir.file("journal"), "--port", "0"},
           dir.file("serve.log"));
  const auto sum = json::parse(web::http_request(d.endpoint(), "GET", "/api/summary").body);
  ASSERT_EQ(sum["depths"].size(), 3u);
  ASSERT_FALSE(sum["tine_theory"].is_null()) << "the triaxial record gives no tine theory";
  std::filesystem::create_directories(artifacts());
  const std::string log = (artifacts() / "chromium-pages.log").string();
  Chromium b(exe, dir.file("profile"), log);

  // ---- the summary: every marker where the browser draws it
  b.navigate(d.url() + "/");
  const auto marks = b.eval(
      "(() => { const c = e => { const r = e.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; };"
      " const out = {}; for (const e of document.querySelectorAll('#summary-chart .point[data-depth]'))"
      " (out[e.dataset.depth] = out[e.dataset.depth] || {})[e.dataset.series] = c(e);"
      " for (const t of document.querySelectorAll('#summary-chart text.error-label'))"
      " out[t.dataset.depth].label = t.textContent;"
      " const p = document.querySelector('#summary-chart'); out.plot_height = +p.dataset.plotHeight *"
      " p.getBoundingClientRect().height / +p.getAttribute('height'); return out; })()");
  const double plot_h = marks["plot_height"];
  ASSERT_GT(plot_h, 200);
  double field_lo = 1e9, field_hi = -1e9;
  for (const auto& row : sum["depths"]) {
    const std::string depth = web::fmt(row["depth_setpoint_mm"].get<double>(), 0);
    ASSERT_TRUE(marks.contains(depth)) << depth << ": " << marks.dump();
    const auto& m = marks[depth];
    ASSERT_TRUE(m.contains("field") && m.contains("simulation")) << depth << ": " << m.dump();
    // Apart: further than a marker's width (10 px) plus a gap, at 220 mm too, where they agree
    // by construction.
    const double dx = m["field"][0].get<double>() - m["simulation"][0].get<double>();
    const double dy = m["field"][1].get<double>() - m["simulation"][1].get<double>();
    EXPECT_GT(std::hypot(dx, dy), 14.0) << depth << " mm: field " << m["field"] << ", simulation " << m["simulation"];
    field_lo = std::min(field_lo, m["field"][1].get<double>());
    field_hi = std::max(field_hi, m["field"][1].get<double>());
    // The sign of each error: 180 and 220 mm above the field, 260 mm below it.
    const double e = row["signed_error_pct"];
    EXPECT_EQ(m["label"], web::signed_pct(e)) << depth;
    EXPECT_EQ(m["label"].get<std::string>().rfind(depth == "260" ? "\u2212" : "+", 0), 0u) << depth << ": " << m["label"];
  }
  // The field's 2.8 to 5.4 kN spans a good part of the plot: the tine line (up to ~15 kN at
  // 260 mm) does not set the scale, it is cut at the top with its values written there.
  EXPECT_GT(field_hi - field_lo, 0.3 * plot_h) << "the comparison is squashed";
  const auto off = b.eval("Array.from(document.querySelectorAll('#summary-chart text.tine-off-scale')).map(t => t.textContent)");
  ASSERT_FALSE(off.empty());
  EXPECT_NE(off.back().get<std::string>().find(
                web::fmt(sum["tine_theory"]["depths"][2]["draft_n"].get<double>() / 1000, 1) + " kN"),
            std::string::npos);
  // The table: the same signed errors, the soil's label with its full name on hover.
  const auto cells = b.eval("Array.from(document.querySelectorAll('table.summary td.error')).map(t => t.textContent)");
  ASSERT_EQ(cells.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(cells[k], web::signed_pct(sum["depths"][k]["signed_error_pct"]));
  EXPECT_EQ(b.eval("document.querySelector('table.summary .soil-label').textContent"),
            "quick, cemented 210 kPa, fitted at 220 mm");
  EXPECT_EQ(b.eval("document.querySelector('table.summary .soil-label').title"),
            "soil model quick-cemented-2.1e+05-5eed0001");
  b.screenshot(artifacts() / "summary-demo-figures.png");

  // ---- the depth page: by default the simulated pass in full, over most of the axis
  b.navigate(d.url() + "/report/depth/260");
  const std::string sim_box =
      "(() => { const s = document.getElementById('depth-chart'); const b = s.querySelector('path[data-series=simulation]').getBBox();"
      " return {x: b.x, w: b.width, left: +s.dataset.plotLeft, pw: +s.dataset.plotWidth, lo: +s.dataset.xLo, hi: +s.dataset.xHi}; })()";
  const auto box = b.eval(sim_box);
  const double left = box["left"], pw = box["pw"];
  EXPECT_GE(box["x"].get<double>(), left - 0.5) << box.dump();  // not cut at either edge
  EXPECT_LE(box["x"].get<double>() + box["w"].get<double>(), left + pw + 0.5) << box.dump();
  EXPECT_GT(box["w"].get<double>(), 0.8 * pw) << "the simulated pass is a spike: " << box.dump();
  EXPECT_LT(box["hi"].get<double>(), 2.0);  // seconds since entry: the 0.8 s pass, not the 16 s runs
  b.screenshot(artifacts() / "depth-260-compare.png");

  // One click to the full runs: a plain link, no script.
  const std::string full = b.eval("document.querySelector('a.range[href*=\"range=full\"]').getAttribute('href')");
  EXPECT_EQ(full, "/report/depth/260?range=full");
  b.navigate(d.url() + full);
  const auto wide = b.eval(sim_box);
  EXPECT_GT(wide["hi"].get<double>(), 10.0);
  EXPECT_LT(wide["w"].get<double>(), 0.2 * wide["pw"].get<double>());
  // The table's windows are on the chart's axis: each run's start handle is where its row says.
  const auto rows = b.eval(
      "(() => { const s = document.getElementById('depth-chart'); const lo = +s.dataset.xLo, hi = +s.dataset.xHi,"
      " left = +s.dataset.plotLeft, pw = +s.dataset.plotWidth; const out = [];"
      " for (const f of document.querySelectorAll('form.window')) {"
      "  const h = s.querySelector('g.handle[data-edge=start][data-run=\"' + f.dataset.run + '\"]');"
      "  const px = +/translate\\(([-0-9.]+)/.exec(h.getAttribute('transform'))[1];"
      "  out.push({handle: lo + (px - left) / pw * (hi - lo), form: +f.elements.start_s.value,"
      "   cell: parseFloat(f.closest('tr').querySelector('td.window').textContent)}); } return out; })()");
  ASSERT_EQ(rows.size(), 2u);
  const double per_px = (wide["hi"].get<double>() - wide["lo"].get<double>()) / pw;
  for (const auto& r : rows) {
    EXPECT_NEAR(r["handle"].get<double>(), r["cell"].get<double>(), 0.05 + per_px) << r.dump();
    EXPECT_NEAR(r["form"].get<double>(), r["cell"].get<double>(), 0.006) << r.dump();
  }
  EXPECT_NE(b.eval("document.querySelector('table.windows').textContent").get<std::string>().find("time since entry / s"),
            std::string::npos);
  b.screenshot(artifacts() / "depth-260-full.png");
  EXPECT_EQ(b.eval("window.furrowErrors.length"), 0);
  for (const auto& e : b.errors()) ADD_FAILURE() << e;
}
