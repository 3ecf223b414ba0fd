#pragma once
// Rebuilding a run's samples from the raw journal: `furrow redecode` (another layout,
// calibration or geometry after the fact) and crash recovery (a run left open).
#include <cstdint>
#include <optional>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::fieldlog {

struct RebuildOverrides {
  std::optional<decoder::FrameLayout> layout;
  std::optional<decoder::Calibration> calibration;
  std::optional<decoder::HitchGeometry> geometry;
  // A journal that missed bytes (a full disk) gives fewer samples than the run holds; the
  // rebuild then refuses, and replaces nothing, unless this is set (`redecode --force`).
  bool allow_fewer_samples = false;
};

struct RebuildResult {
  std::int64_t samples = 0;
  std::uint64_t journal_end = 0;  // offset past the last whole record used
  store::RunSummary summary;
};

// Replaces the run's samples with those decoded from its journal span (to the journal's last
// whole record if the span is open), in one transaction, and updates its summary. The run's
// own layout, calibration and geometry are used unless overridden; the tare window it was
// started with is applied again. `new_state` (e.g. interrupted) is set if given. Throws
// furrow::Error, and changes nothing, when the journal gives fewer samples than the run holds
// (see RebuildOverrides::allow_fewer_samples).
RebuildResult rebuild_run_from_journal(store::RunStore& store, std::int64_t run_id, const RebuildOverrides& o = {},
                                       const std::optional<store::RunState>& new_state = std::nullopt);

}  // namespace furrow::fieldlog
