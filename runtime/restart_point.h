#pragma once
/// @file
/// Restart points (docs/faults.md): a window start is an exact one (docs/design.md#the-rules-every-run-keeps). A participant
/// keeps no state between windows but its converged samples, so a run's whole restart state at
/// the start of window n (step s = n W) is every role's converged samples that window n and the
/// ones after it still read: steps s - tau/h - 2 .. s (the tau link reads tau/h steps back,
/// Jacobi's extrapolation one more), the left leg's history included. The orchestrator's recorder
/// holds exactly those; restoring them into fresh stores and going on from window n gives the
/// bytes of a run that never stopped.

#include <cstdint>
#include <functional>
#include <vector>

#include "runtime/messages.h"

namespace kneecosim {

struct RestartPoint {
  std::int64_t window = 0;      ///< the window the run goes on with
  std::int64_t step = 0;        ///< its first step: rows 0 .. step are recorded
  std::vector<Sample> samples;  ///< every role's converged samples the rest of the run reads
};

}  // namespace kneecosim
