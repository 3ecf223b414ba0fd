#include "furrow/fieldlog/rebuild.hpp"

#include "furrow/common/error.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/decoder/pipeline.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::fieldlog {

RebuildResult rebuild_run_from_journal(store::RunStore& st, std::int64_t run_id, const RebuildOverrides& o,
                                       const std::optional<store::RunState>& new_state) {
  const auto run = st.get_run(run_id);
  if (!run) throw Error(st.db().path() + ": no run with id " + std::to_string(run_id));
  if (!run->journal)
    throw Error("run " + std::to_string(run_id) + " has no raw journal (it was imported from " + run->info.source +
                "); replay the recording instead");
  const std::string where = "run " + std::to_string(run_id);
  const auto layout = o.layout ? *o.layout : decoder::FrameLayout::from_json(run->info.layout, where + " layout");
  auto cal = o.calibration ? *o.calibration : decoder::Calibration::from_json(run->info.calibration, where + " calibration");
  const auto geom = o.geometry ? *o.geometry : decoder::HitchGeometry::from_json(run->info.geometry, where + " geometry");
  cal.check_channel_count(layout.channels.size(), "calibration '" + cal.name + "'");
  if (run->tare_window_s) {
    cal.tare.mode = decoder::TareMode::window;
    cal.tare.window_s = *run->tare_window_s;
  }
  decoder::Pipeline pipeline(layout, cal, geom.links_at(run->info.depth_setpoint_mm));
  daq::JournalReader reader(run->journal->path);
  const std::uint64_t to = run->journal->end ? static_cast<std::uint64_t>(*run->journal->end) : UINT64_MAX;
  RebuildResult r;
  // Everything in one transaction: a refusal below rolls the deletion back.
  sql::Transaction tx(st.db());
  st.delete_samples(run_id);
  store::SampleAppender out(st, run_id);
  r.journal_end = reader.for_each(
      [&](const daq::JournalRecord& rec) {
        pipeline.feed(rec.bytes, out.pending());
        out.flush_if_full();
      },
      static_cast<std::uint64_t>(run->journal->start), to);
  pipeline.finish(out.pending());
  const std::int64_t held = run->summary.sample_count;
  if (out.count() < held && !o.allow_fewer_samples) {
    const auto losses = st.journal_losses(run_id);
    std::int64_t chunks = 0;
    for (const auto& l : losses) chunks += l.chunks;
    throw Error(where + ": its journal span gives " + std::to_string(out.count()) + " samples, the run holds " +
                std::to_string(held) +
                (losses.empty() ? std::string(" (the journal ends early or was damaged)")
                                : " (the journal missed " + std::to_string(chunks) + " chunks in " +
                                      std::to_string(losses.size()) + " stretches: see the run's journal_losses)") +
                "; nothing was replaced. To replace the samples with the journal's anyway, use --force");
  }
  r.summary = out.summary(pipeline.counters(), pipeline.zero_counts());
  r.samples = r.summary.sample_count;
  st.finish_run(run_id, r.summary, new_state.value_or(run->state == store::RunState::open ? store::RunState::interrupted : run->state));
  auto span = *run->journal;
  span.end = static_cast<std::int64_t>(r.journal_end);
  st.set_journal(run_id, span);
  if (o.layout || o.calibration || o.geometry) st.set_config_json(run_id, layout.to_json(), cal.to_json(), geom.to_json());
  tx.commit();
  return r;
}

}  // namespace furrow::fieldlog
