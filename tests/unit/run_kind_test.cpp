// A run's mode and transport: the names run.json and the checkpoint file use, and bad names
// refused naming the valid ones.

#include "orchestrator/run_kind.h"

#include <gtest/gtest.h>

#include <string>

#include "model/errors.h"

namespace kneecosim {
namespace {

TEST(RunKind, NamesRoundTrip) {
  for (const RunMode mode : {RunMode::kCosim, RunMode::kMonolithic, RunMode::kReference}) {
    EXPECT_EQ(ParseRunMode(RunModeName(mode), "mode"), mode);
  }
  for (const RunTransport transport :
       {RunTransport::kInProcess, RunTransport::kDds, RunTransport::kNone}) {
    EXPECT_EQ(ParseRunTransport(RunTransportName(transport), "transport"), transport);
  }
  EXPECT_STREQ(RunTransportName(RunTransport::kInProcess), "inproc");
  EXPECT_STREQ(RunTransportName(RunTransport::kNone), "none");
}

TEST(RunKind, AOneSolveModeHasNoTransport) {
  EXPECT_EQ(TransportOf(RunMode::kMonolithic, RunTransport::kDds), RunTransport::kNone);
  EXPECT_EQ(TransportOf(RunMode::kReference, RunTransport::kInProcess), RunTransport::kNone);
  EXPECT_EQ(TransportOf(RunMode::kCosim, RunTransport::kDds), RunTransport::kDds);
}

TEST(RunKind, ABadNameSaysWhatIsValid) {
  try {
    ParseRunMode("mono", "x/checkpoint: mode");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_EQ(std::string(error.what()),
              "x/checkpoint: mode = mono: not a mode; valid: cosim, monolithic, reference");
  }
  EXPECT_THROW(ParseRunTransport("udp", "transport"), ConfigError);
}

}  // namespace
}  // namespace kneecosim
