#pragma once
/// @file
/// What kind of run a run is: its mode and its transport, as run.json and the checkpoint file
/// name them (docs/running.md, "run.json").

#include <string>
#include <string_view>

namespace kneecosim {

/// What steps the run.
enum class RunMode {
  kCosim,       ///< the three participants co-simulated ("cosim")
  kMonolithic,  ///< one CVODE solve of the whole system in this process ("monolithic")
  kReference,   ///< the whole system with an 8th-order Runge-Kutta at rtol 1e-13 ("reference")
};

/// Where the participants run.
enum class RunTransport {
  kInProcess,  ///< all three in this process ("inproc")
  kDds,        ///< four processes over Fast DDS ("dds")
  kNone,       ///< a one-solve mode has no participants to place ("none")
};

const char* RunModeName(RunMode mode);
const char* RunTransportName(RunTransport transport);
/// The mode named `name`; ConfigError "`what` = NAME: ...; valid: cosim, monolithic, reference".
RunMode ParseRunMode(std::string_view name, std::string_view what);
/// The transport named `name`; ConfigError naming `what` and the valid names.
RunTransport ParseRunTransport(std::string_view name, std::string_view what);

/// The transport a run of `mode` has when `transport` is asked for: kNone for a one-solve mode.
inline RunTransport TransportOf(RunMode mode, RunTransport transport) {
  return mode == RunMode::kCosim ? transport : RunTransport::kNone;
}

}  // namespace kneecosim
