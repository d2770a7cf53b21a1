// Scenario files: every kind of bad input gives a ConfigError whose single line names the file,
// the key, the value and what is valid; good input and --set overrides land in the Scenario.

#include "config/scenario_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "model/errors.h"

namespace kneecosim {
namespace {

const char* kMinimal = "[model]\nx = 2.0\n";

std::string ErrorOf(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  try {
    ParseScenario(toml, "bad.toml", overrides);
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
    EXPECT_EQ(message.rfind("bad.toml", 0), 0u) << "does not name the file: " << message;
    return message;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << toml;
  return "";
}

void ExpectMentions(const std::string& message, std::initializer_list<const char*> parts) {
  for (const char* part : parts) {
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' missing in: " << message;
  }
}

TEST(ScenarioLoader, DefaultsAndOverrides) {
  const Scenario s =
      ParseScenario(kMinimal, "paper.toml",
                    {"model.x=4", "crank.kinematics=planar", "cosim.step=0.0005", "model.c=3"});
  EXPECT_EQ(s.drive.muscle_length_change_cm, 4.0);
  EXPECT_EQ(s.crank.kinematics, model::Kinematics::kPlanar);
  EXPECT_EQ(s.cosim.step_s, 0.0005);
  EXPECT_EQ(s.right_drive_gain, 1.5);  // c_right defaults to c / 2
  EXPECT_EQ(s.StepCount(), 20000);
  EXPECT_EQ(s.DelaySteps(), 200);
  EXPECT_EQ(s.name, "paper");
}

TEST(ScenarioLoader, PedalsInitialState) {
  const Scenario s = ParseScenario(
      "[initial]\nleft_q = \"pedals\"\nleft_qdot = \"pedals\"\ncrank_omega = 2.0\n", "p.toml");
  EXPECT_TRUE(s.initial.left_from_pedals);
  const KneeInitial left = ResolveKneeInitial(s, model::Side::kLeft);
  EXPECT_NEAR(left.q_rad, 0.5 + 0.5 * std::cos(s.initial.crank_theta_rad), 1e-15);
  EXPECT_NEAR(left.qdot_rad_s, -0.5 * std::sin(s.initial.crank_theta_rad) * 2.0, 1e-15);
}

TEST(ScenarioLoader, BadInputsNameFileKeyValueAndValidChoice) {
  ExpectMentions(ErrorOf("[model]\nx = 2\nJ = 0\n"), {"model.J", "0", "> 0"});
  ExpectMentions(ErrorOf("[model]\na = -1\n"), {"model.a", "-1", "> 0"});
  ExpectMentions(ErrorOf("[model]\nb = 0.0\n"), {"model.b", "> 0"});
  ExpectMentions(ErrorOf("[model]\nx = nan\n"), {"model.x", "nan", "not finite"});
  ExpectMentions(ErrorOf("[model]\nx = inf\n"), {"model.x", "inf", "not finite"});
  ExpectMentions(ErrorOf("[model]\nJ = \"heavy\"\n"), {"model.J", "heavy", "number"});
  ExpectMentions(ErrorOf("[model]\nJay = 1\n"), {"model.Jay", "unknown key", "J"});
  ExpectMentions(ErrorOf("[modle]\nJ = 1\n"), {"modle", "unknown table", "model"});
  ExpectMentions(ErrorOf("[cosim]\nstep = 0\n"), {"cosim.step", "> 0"});
  ExpectMentions(ErrorOf("[cosim]\nstep = -0.001\n"), {"cosim.step", "-0.001"});
  ExpectMentions(ErrorOf("[cosim]\nt_end = 0\n"), {"cosim.t_end", "> 0"});
  ExpectMentions(ErrorOf("[cosim]\nstep = 0.003\n"), {"model.tau / cosim.step", "whole number"});
  ExpectMentions(ErrorOf("[cosim]\nstep = 0.2\nt_end = 10\n"), {"model.tau / cosim.step", ">= 1"});
  ExpectMentions(ErrorOf("[cosim]\nrtol = 0\n"), {"cosim.rtol", "> 0"});
  ExpectMentions(ErrorOf("[cosim]\natol = -1e-12\n"), {"cosim.atol", "> 0"});
  ExpectMentions(ErrorOf("[cosim]\nextrapolation = 2\n"), {"cosim.extrapolation", "0 or 1"});
  ExpectMentions(ErrorOf("[crank]\nkinematics = \"elliptic\"\n"),
                 {"crank.kinematics", "elliptic", "cosine", "planar"});
  ExpectMentions(ErrorOf("[model\nx = 1\n"), {"malformed TOML"});
  ExpectMentions(ErrorOf("[initial]\nleft_q = \"feet\"\n"), {"initial.left_q", "feet", "pedals"});
  ExpectMentions(ErrorOf("[sweep]\nkey = \"model.J\"\nvalues = [1, -2]\n"),
                 {"model.J", "-2", "> 0"});
  ExpectMentions(ErrorOf("[sweep]\nkey = \"model.nope\"\nvalues = [1]\n"),
                 {"sweep.key", "model.nope"});
}

TEST(ScenarioLoader, BadOverrides) {
  ExpectMentions(ErrorOf(kMinimal, {"model.J=-3"}), {"--set model.J=-3", "model.J", "> 0"});
  ExpectMentions(ErrorOf(kMinimal, {"model.K=1"}), {"model.K", "unknown key"});
  ExpectMentions(ErrorOf(kMinimal, {"J=1"}), {"table.key=value"});
  ExpectMentions(ErrorOf(kMinimal, {"crank.kinematics=fancy"}), {"fancy", "cosine"});
}

TEST(ScenarioLoader, MissingFileIsAConfigError) {
  try {
    LoadScenario("/nonexistent/kneecosim.toml");
    FAIL();
  } catch (const ConfigError& error) {
    ExpectMentions(error.what(), {"/nonexistent/kneecosim.toml", "no such file"});
  }
}

TEST(ScenarioLoader, JsonRoundTripIsExact) {
  const Scenario s = ParseScenario(
      "[model]\nx = 2.123456789012345\n[initial]\nright_q = \"pedals\"\n"
      "[sweep]\nkey = \"model.J\"\nvalues = [1, 2.5]\nfigure = \"fig7\"\n",
      "s.toml", {"cosim.step=0.0005"});
  const Scenario back = ScenarioFromJson(ScenarioToJson(s), "json");
  EXPECT_EQ(ScenarioToJson(back), ScenarioToJson(s));
  EXPECT_EQ(back.drive.muscle_length_change_cm, 2.123456789012345);
  EXPECT_TRUE(back.initial.right_from_pedals);
  ASSERT_TRUE(back.sweep.has_value());
  EXPECT_EQ(back.sweep->values.size(), 2u);
  EXPECT_EQ(ScenarioHash(back), ScenarioHash(s));
  EXPECT_NE(ScenarioHash(ParseScenario(kMinimal, "a.toml", {"model.x=3"})), ScenarioHash(s));
}

TEST(ScenarioLoader, SweepPointSetsTheKey) {
  const Scenario s = ParseScenario("[sweep]\nkey = \"model.a\"\nvalues = [1, 10]\n", "fig8.toml");
  const Scenario point = SweepPoint(s, 1);
  EXPECT_EQ(point.knee.damping, 10.0);
  EXPECT_FALSE(point.sweep.has_value());
}

// Issue 12: --set is trimmed, a number beyond a double is not a string, --set reaches [sweep],
// and every sweep point is validated when the file is read.
TEST(ScenarioLoader, OverridesAreTrimmedAndNumbersStayNumbers) {
  const Scenario s = ParseScenario(kMinimal, "paper.toml", {" model.x = 4 ", "model . c_right=2"});
  EXPECT_EQ(s.drive.muscle_length_change_cm, 4.0);
  EXPECT_EQ(s.right_drive_gain, 2.0);  // given, so not c / 2
  ExpectMentions(ErrorOf(kMinimal, {"model.J=1e400"}),
                 {"model.J = 1e400", "beyond the range of a double", "> 0"});
}

TEST(ScenarioLoader, SetReachesTheSweep) {
  const std::string sweep = "[sweep]\nkey = \"model.a\"\nvalues = [1, 10]\n";
  const Scenario s = ParseScenario(sweep, "fig8.toml", {"sweep.values=[1,3]"});
  ASSERT_TRUE(s.sweep.has_value());
  EXPECT_EQ(s.sweep->values, (std::vector<double>{1, 3}));
  const Scenario made =
      ParseScenario(kMinimal, "p.toml", {"sweep.key=model.J", "sweep.values=[2]"});
  ASSERT_TRUE(made.sweep.has_value());
  EXPECT_EQ(made.sweep->key, "model.J");
  ExpectMentions(ErrorOf(sweep, {"sweep.values=[1, -1]"}), {"--set sweep.values=[1, -1]", "-1"});
  ExpectMentions(ErrorOf(sweep, {"sweep.colour=red"}), {"sweep.colour", "key, values, figure"});
}

TEST(ScenarioLoader, EverySweepPointIsValidatedUpFront) {
  ExpectMentions(ErrorOf("[sweep]\nkey = \"cosim.step\"\nvalues = [0.001, 0.0005, 0.003]\n"),
                 {"point cosim.step = 0.003", "model.tau / cosim.step", "whole number"});
  ExpectMentions(ErrorOf("[sweep]\nkey = \"model.J\"\nvalues = [1, 2, 1]\n"), {"appears twice"});
  ExpectMentions(ErrorOf("[sweep]\nkey = \"model.J\"\nvalues = [1]\nfigure = \"../x\"\n"),
                 {"sweep.figure", "fig6"});
}

}  // namespace
}  // namespace kneecosim
