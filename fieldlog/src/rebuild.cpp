#include "furrow/fieldlog/rebuild.hpp"

#include "furrow/common/error.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"

namespace furrow::fieldlog {

RebuildResult rebuild_run_from_journal(store::RunStore& st, std::int64_t run_id, const RebuildOverrides& o,
                                       const std::optional<std::string>& new_state) {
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
  decoder::FrameDecoder dec(layout);
  decoder::SampleBuilder builder(cal, geom.links_at(run->info.depth_setpoint_mm));
  std::vector<decoder::Frame> frames;
  std::vector<decoder::Sample> samples;
  daq::JournalReader reader(run->journal->path);
  const std::uint64_t to = run->journal->end ? static_cast<std::uint64_t>(*run->journal->end) : UINT64_MAX;
  RebuildResult r;
  r.journal_end = reader.for_each(
      [&](const daq::JournalRecord& rec) {
        frames.clear();
        dec.feed(rec.bytes, frames);
        for (const auto& f : frames) builder.push(f, samples);
      },
      static_cast<std::uint64_t>(run->journal->start), to);
  frames.clear();
  dec.finish(frames);
  for (const auto& f : frames) builder.push(f, samples);
  builder.finish(samples);

  sql::Transaction tx(st.db());
  st.delete_samples(run_id);
  st.append_samples(run_id, samples);
  r.summary = store::summarise(samples, dec.counters(), builder.zero_counts());
  r.samples = static_cast<std::int64_t>(samples.size());
  st.finish_run(run_id, r.summary, new_state.value_or(run->state == "open" ? "interrupted" : run->state));
  auto span = *run->journal;
  span.end = static_cast<std::int64_t>(r.journal_end);
  st.set_journal(run_id, span);
  if (o.layout || o.calibration || o.geometry) st.set_config_json(run_id, layout.to_json(), cal.to_json(), geom.to_json());
  tx.commit();
  return r;
}

}  // namespace furrow::fieldlog
