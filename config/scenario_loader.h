#pragma once
/// @file
/// Scenario files (TOML, toml++) and --set overrides -> a validated Scenario.
///
/// Tables and keys (docs/running.md#scenario-keys):
///   [scenario] name description
///   [model]    x J a b c c_right tau excitation_frequency
///   [crank]    inertia damping stiffness link_damping q0 amplitude kinematics
///              radius thigh shank hip_x hip_y            (planar kinematics geometry, metres)
///   [initial]  left_q left_qdot right_q right_qdot crank_theta crank_omega
///              (a knee value may be "pedals": where the pedal puts it)
///   [cosim]    t_end step rtol atol scheme window tolerance max_iterations extrapolation
///   [sweep]    key values figure
/// Every error is a ConfigError whose one-line message names the file, the key, the value and
/// what would be valid.

#include <filesystem>
#include <string>
#include <vector>

#include "runtime/scenario.h"

namespace kneecosim {

/// Reads `file`, applies `overrides` ("table.key=value", value in TOML syntax or a bare
/// string), validates. Throws ConfigError.
Scenario LoadScenario(const std::filesystem::path& file,
                      const std::vector<std::string>& overrides = {});

/// Same from TOML text; `source` names it in messages.
Scenario ParseScenario(const std::string& toml_text, const std::string& source,
                       const std::vector<std::string>& overrides = {});

/// The point `index` of a sweep scenario: a copy with the swept key set, sweep removed.
Scenario SweepPoint(const Scenario& sweep, std::size_t index);

/// Canonical JSON of every key (sorted, doubles round-trip exact): what participants receive
/// over DDS and what the scenario hash is taken of.
std::string ScenarioToJson(const Scenario& scenario);
/// Inverse of ScenarioToJson; validates like a file.
Scenario ScenarioFromJson(const std::string& json, const std::string& source);

/// SHA-256 (hex) of ScenarioToJson.
std::string ScenarioHash(const Scenario& scenario);

/// SHA-256 (hex) of a file's bytes.
std::string Sha256OfFile(const std::filesystem::path& file);

/// True if `file` is valid TOML that sets no key at all (every default applies).
bool ScenarioFileSetsNoKey(const std::filesystem::path& file);

/// The [scenario] description of `file` ("" if it has none). Throws ConfigError like
/// LoadScenario for a file that cannot be read or parsed.
std::string ScenarioDescription(const std::filesystem::path& file);

/// "model.x, model.J, ...": every valid key, for help texts.
std::string ValidKeysList();

}  // namespace kneecosim
