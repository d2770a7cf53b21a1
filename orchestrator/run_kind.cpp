#include "orchestrator/run_kind.h"

#include <fmt/format.h>

#include "model/errors.h"

namespace kneecosim {

const char* RunModeName(RunMode mode) {
  switch (mode) {
    case RunMode::kCosim:
      return "cosim";
    case RunMode::kMonolithic:
      return "monolithic";
    case RunMode::kReference:
      return "reference";
  }
  return "cosim";
}

const char* RunTransportName(RunTransport transport) {
  switch (transport) {
    case RunTransport::kInProcess:
      return "inproc";
    case RunTransport::kDds:
      return "dds";
    case RunTransport::kNone:
      return "none";
  }
  return "none";
}

RunMode ParseRunMode(std::string_view name, std::string_view what) {
  for (const RunMode mode : {RunMode::kCosim, RunMode::kMonolithic, RunMode::kReference}) {
    if (name == RunModeName(mode)) return mode;
  }
  throw ConfigError(
      fmt::format("{} = {}: not a mode; valid: cosim, monolithic, reference", what, name));
}

RunTransport ParseRunTransport(std::string_view name, std::string_view what) {
  for (const RunTransport transport :
       {RunTransport::kInProcess, RunTransport::kDds, RunTransport::kNone}) {
    if (name == RunTransportName(transport)) return transport;
  }
  throw ConfigError(fmt::format("{} = {}: not a transport; valid: inproc, dds, none", what, name));
}

}  // namespace kneecosim
