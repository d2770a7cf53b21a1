#include "config/scenario_loader.h"

#include <fmt/format.h>
#include <openssl/evp.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <variant>
#include <vector>

#include "model/errors.h"

namespace kneecosim {
namespace {

/// A key's value once read from TOML, JSON or --set.
using Value = std::variant<double, std::string>;

enum class Kind { kNumber, kString, kNumberOrPedals, kNumberList };

struct KeySpec {
  std::string table;
  std::string name;
  Kind kind;
  std::string valid;  ///< what is valid, for messages
  /// Returns true if valid (numbers are already known to be finite).
  std::function<bool(const Value&)> check;
  std::function<void(Scenario&, const Value&)> set;
  std::function<Value(const Scenario&)> get;
  std::string FullName() const { return table + "." + name; }
};

double Num(const Value& v) { return std::get<double>(v); }

std::function<bool(const Value&)> Positive() {
  return [](const Value& v) { return Num(v) > 0.0; };
}
std::function<bool(const Value&)> NonNegative() {
  return [](const Value& v) { return Num(v) >= 0.0; };
}
std::function<bool(const Value&)> AnyFinite() {
  return [](const Value&) { return true; };
}

#define KC_NUMBER(TABLE, NAME, VALID, CHECK, FIELD)            \
  KeySpec {                                                    \
    TABLE, NAME, Kind::kNumber, VALID, CHECK,                  \
        [](Scenario& s, const Value& v) { s.FIELD = Num(v); }, \
        [](const Scenario& s) -> Value { return s.FIELD; }     \
  }

#define KC_PEDALS(NAME, FIELD, FLAG)                                                      \
  KeySpec {                                                                               \
    "initial", NAME, Kind::kNumberOrPedals, "a finite number or \"pedals\"", AnyFinite(), \
        [](Scenario& s, const Value& v) {                                                 \
          s.initial.FLAG = std::holds_alternative<std::string>(v);                        \
          if (!s.initial.FLAG) s.initial.FIELD = Num(v);                                  \
        },                                                                                \
        [](const Scenario& s) -> Value {                                                  \
          if (s.initial.FLAG) return std::string("pedals");                               \
          return s.initial.FIELD;                                                         \
        }                                                                                 \
  }

const std::vector<KeySpec>& Keys() {
  static const std::vector<KeySpec> keys = {
      {"scenario", "name", Kind::kString, "a string", [](const Value&) { return true; },
       [](Scenario& s, const Value& v) { s.name = std::get<std::string>(v); },
       [](const Scenario& s) -> Value { return s.name; }},
      {"scenario", "description", Kind::kString, "a string", [](const Value&) { return true; },
       [](Scenario&, const Value&) {}, [](const Scenario&) -> Value { return std::string(); }},
      KC_NUMBER("model", "x", "a finite number (cm)", AnyFinite(), drive.muscle_length_change_cm),
      KC_NUMBER("model", "J", "a number > 0", Positive(), knee.inertia),
      KC_NUMBER("model", "a", "a number > 0", Positive(), knee.damping),
      KC_NUMBER("model", "b", "a number > 0", Positive(), knee.cubic_stiffness),
      KC_NUMBER("model", "c", "a finite number", AnyFinite(), left_drive_gain),
      KC_NUMBER("model", "c_right", "a finite number", AnyFinite(), right_drive_gain),
      KC_NUMBER("model", "tau", "a number > 0 (s)", Positive(), drive.tau_s),
      KC_NUMBER("model", "excitation_frequency", "a finite number (rad/s)", AnyFinite(),
                drive.excitation_frequency_rad_s),
      KC_NUMBER("crank", "inertia", "a number > 0", Positive(), crank.inertia),
      KC_NUMBER("crank", "damping", "a number >= 0", NonNegative(), crank.damping),
      KC_NUMBER("crank", "stiffness", "a number >= 0", NonNegative(), crank.cleat_stiffness),
      KC_NUMBER("crank", "link_damping", "a number >= 0", NonNegative(), crank.cleat_damping),
      KC_NUMBER("crank", "q0", "a finite number (rad)", AnyFinite(), crank.q0_rad),
      KC_NUMBER("crank", "amplitude", "a finite number (rad)", AnyFinite(), crank.amplitude_rad),
      {"crank", "kinematics", Kind::kString, "\"cosine\" or \"planar\"",
       [](const Value& v) {
         const auto& s = std::get<std::string>(v);
         return s == "cosine" || s == "planar";
       },
       [](Scenario& s, const Value& v) {
         s.crank.kinematics = std::get<std::string>(v) == "planar" ? model::Kinematics::kPlanar
                                                                   : model::Kinematics::kCosine;
       },
       [](const Scenario& s) -> Value { return model::KinematicsName(s.crank.kinematics); }},
      KC_NUMBER("crank", "radius", "a number > 0 (m)", Positive(), crank.planar.crank_radius_m),
      KC_NUMBER("crank", "thigh", "a number > 0 (m)", Positive(), crank.planar.thigh_length_m),
      KC_NUMBER("crank", "shank", "a number > 0 (m)", Positive(), crank.planar.shank_length_m),
      KC_NUMBER("crank", "hip_x", "a finite number (m)", AnyFinite(), crank.planar.hip_x_m),
      KC_NUMBER("crank", "hip_y", "a finite number (m)", AnyFinite(), crank.planar.hip_y_m),
      KC_PEDALS("left_q", left_q_rad, left_from_pedals),
      KC_PEDALS("left_qdot", left_qdot_rad_s, left_qdot_from_pedals),
      KC_PEDALS("right_q", right_q_rad, right_from_pedals),
      KC_PEDALS("right_qdot", right_qdot_rad_s, right_qdot_from_pedals),
      KC_NUMBER("initial", "crank_theta", "a finite number (rad)", AnyFinite(),
                initial.crank_theta_rad),
      KC_NUMBER("initial", "crank_omega", "a finite number (rad/s)", AnyFinite(),
                initial.crank_omega_rad_s),
      KC_NUMBER("cosim", "t_end", "a number > 0 (s)", Positive(), cosim.t_end_s),
      KC_NUMBER("cosim", "step", "a number > 0 (s)", Positive(), cosim.step_s),
      KC_NUMBER("cosim", "rtol", "a number > 0", Positive(), cosim.tolerances.relative),
      KC_NUMBER("cosim", "atol", "a number > 0", Positive(), cosim.tolerances.absolute),
      {"cosim", "extrapolation", Kind::kNumber, "0 or 1",
       [](const Value& v) { return Num(v) == 0.0 || Num(v) == 1.0; },
       [](Scenario& s, const Value& v) { s.cosim.extrapolation_order = static_cast<int>(Num(v)); },
       [](const Scenario& s) -> Value { return static_cast<double>(s.cosim.extrapolation_order); }},
      {"cosim", "scheme", Kind::kString, "\"waveform\" or \"jacobi\"",
       [](const Value& v) {
         const auto& s = std::get<std::string>(v);
         return s == "waveform" || s == "jacobi";
       },
       [](Scenario& s, const Value& v) {
         s.cosim.scheme =
             std::get<std::string>(v) == "jacobi" ? CosimScheme::kJacobi : CosimScheme::kWaveform;
       },
       [](const Scenario& s) -> Value { return std::string(CosimSchemeName(s.cosim.scheme)); }},
      {"cosim", "window", Kind::kNumber,
       fmt::format("a whole number of macro steps from 1 to {} (0: tau / step)", kMaxWindowSteps),
       [](const Value& v) {
         return Num(v) >= 0 && Num(v) <= kMaxWindowSteps && Num(v) == std::floor(Num(v));
       },
       [](Scenario& s, const Value& v) {
         s.cosim.window_steps = static_cast<std::int64_t>(Num(v));
       },
       // 0 (not given) stands for tau / h: Scenario::WindowSteps() resolves it.
       [](const Scenario& s) -> Value { return static_cast<double>(s.cosim.window_steps); }},
      KC_NUMBER("cosim", "tolerance", "a number > 0 (residual, the signals' own units)", Positive(),
                cosim.tolerance),
      {"cosim", "max_iterations", Kind::kNumber, "a whole number from 1 to 1000",
       [](const Value& v) { return Num(v) >= 1 && Num(v) <= 1000 && Num(v) == std::floor(Num(v)); },
       [](Scenario& s, const Value& v) { s.cosim.max_iterations = static_cast<int>(Num(v)); },
       [](const Scenario& s) -> Value { return static_cast<double>(s.cosim.max_iterations); }},
      {"cosim", "checkpoint_every", Kind::kNumber,
       "a whole number of macro steps >= 0, a multiple of the window (0: one window, or tau / "
       "step for jacobi)",
       [](const Value& v) { return Num(v) >= 0 && Num(v) <= 1e9 && Num(v) == std::floor(Num(v)); },
       [](Scenario& s, const Value& v) {
         s.cosim.checkpoint_every = static_cast<std::int64_t>(Num(v));
       },
       [](const Scenario& s) -> Value { return static_cast<double>(s.cosim.checkpoint_every); }},
  };
  return keys;
}

#undef KC_NUMBER
#undef KC_PEDALS

const std::vector<std::string> kSweepKeys = {"key", "values", "figure"};

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

std::string ShowValue(const Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return fmt::format("{}", *d);
  return Quote(std::get<std::string>(v));
}

[[noreturn]] void Fail(const std::string& source, const std::string& key, const std::string& value,
                       const std::string& reason) {
  throw ConfigError(fmt::format("{}: {} = {}: {}", source, key, value, reason));
}

const KeySpec* FindKey(const std::string& table, const std::string& name) {
  for (const KeySpec& key : Keys()) {
    if (key.table == table && key.name == name) return &key;
  }
  return nullptr;
}

std::string KeysOfTable(const std::string& table) {
  std::string list;
  for (const KeySpec& key : Keys()) {
    if (key.table == table) list += (list.empty() ? "" : ", ") + key.name;
  }
  return list;
}

std::string TableNames() { return "scenario, model, crank, initial, cosim, sweep"; }

/// Validates and stores one value.
void Apply(Scenario& scenario, const KeySpec& key, const Value& value, const std::string& source) {
  const std::string full = key.FullName();
  if (const auto* d = std::get_if<double>(&value)) {
    if (key.kind == Kind::kString) Fail(source, full, ShowValue(value), "expected " + key.valid);
    if (!std::isfinite(*d))
      Fail(source, full, ShowValue(value), "not finite; expected " + key.valid);
  } else {
    const bool pedals =
        key.kind == Kind::kNumberOrPedals && std::get<std::string>(value) == "pedals";
    if (key.kind != Kind::kString && !pedals) {
      Fail(source, full, ShowValue(value), "expected " + key.valid);
    }
  }
  if (!key.check(value)) Fail(source, full, ShowValue(value), "expected " + key.valid);
  key.set(scenario, value);
}

/// A TOML node as written in the file, for messages.
std::string ShowNode(const toml::node& node) {
  std::ostringstream shown;
  node.visit([&shown](auto&& element) { shown << element; });
  return shown.str();
}

/// A TOML node as a Value, or a type error.
Value FromToml(const toml::node& node, const KeySpec& key, const std::string& source) {
  if (auto d = node.value_exact<double>()) return *d;
  if (auto i = node.value_exact<std::int64_t>()) return static_cast<double>(*i);
  if (auto s = node.value_exact<std::string>()) return *s;
  Fail(source, key.FullName(), ShowNode(node), "wrong type; expected " + key.valid);
}

/// Checks that involve several keys (defined below; the sweep points use it).
void ValidateTogether(const Scenario& s, const std::string& source);

void ApplySweep(Scenario& scenario, const toml::table& sweep, const std::string& source) {
  for (auto&& [name, node] : sweep) {
    if (std::find(kSweepKeys.begin(), kSweepKeys.end(), std::string(name.str())) ==
        kSweepKeys.end()) {
      Fail(source, "sweep." + std::string(name.str()), "...",
           "unknown key; valid keys of [sweep]: key, values, figure");
    }
  }
  Sweep result;
  const auto key = sweep["key"].value<std::string>();
  if (!key) Fail(source, "sweep.key", "(missing)", "expected a key name such as \"model.J\"");
  const auto dot = key->find('.');
  const KeySpec* spec =
      dot == std::string::npos ? nullptr : FindKey(key->substr(0, dot), key->substr(dot + 1));
  if (spec == nullptr || spec->kind != Kind::kNumber) {
    Fail(source, "sweep.key", Quote(*key), "expected a numeric key such as \"model.J\"");
  }
  result.key = *key;
  const toml::array* values = sweep["values"].as_array();
  if (values == nullptr) {
    Fail(source, "sweep.values", "(missing)", "expected a non-empty array of numbers");
  }
  if (values->empty()) {
    Fail(source, "sweep.values", "[]", "an empty sweep; expected a non-empty array of numbers");
  }
  // Every point is validated here, before the first one runs.
  for (const toml::node& node : *values) {
    const Value v = FromToml(node, *spec, source + " [sweep]");
    const std::string point = fmt::format("{} [sweep] point {} = {}", source, *key, ShowValue(v));
    Scenario probe = scenario;
    Apply(probe, *spec, v, point);
    ValidateTogether(probe, point);
    if (std::find(result.values.begin(), result.values.end(), Num(v)) != result.values.end()) {
      Fail(source, "sweep.values", ShowNode(*values),
           fmt::format("{} appears twice; expected distinct values (one folder each)",
                       ShowValue(v)));
    }
    result.values.push_back(Num(v));
  }
  result.figure = sweep["figure"].value_or<std::string>("");
  if (!result.figure.empty() && result.figure != "fig6" && result.figure != "fig7" &&
      result.figure != "fig8") {
    Fail(source, "sweep.figure", Quote(result.figure), "expected \"fig6\", \"fig7\" or \"fig8\"");
  }
  scenario.sweep = result;
}

/// Trims blanks around a --set part ("model.x = 4" is "model.x=4").
std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

/// `--set sweep.KEY=VALUE`: merged into the [sweep] table (applied once every other key is set).
void OverrideSweep(toml::table& sweep, const std::string& name, const std::string& text,
                   const std::string& where) {
  if (std::find(kSweepKeys.begin(), kSweepKeys.end(), name) == kSweepKeys.end()) {
    Fail(where, "sweep." + name, text, "unknown key; valid keys of [sweep]: key, values, figure");
  }
  try {
    toml::table parsed = toml::parse("v = " + text);
    sweep.insert_or_assign(name, std::move(*parsed.get("v")));
  } catch (const toml::parse_error&) {
    if (name == "values") {
      Fail(where, "sweep.values", text, "expected an array of numbers such as [1, 2, 4]");
    }
    sweep.insert_or_assign(name, text);  // a bare word: sweep.key=model.J
  }
}

void ApplyOverride(Scenario& scenario, toml::table& sweep, const std::string& assignment,
                   const std::string& source) {
  const std::string where = source + " (--set " + assignment + ")";
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    throw ConfigError(
        fmt::format("{}: '{}' is not table.key=value; expected e.g. model.x=4 (every "
                    "key: docs/running.md)",
                    where, assignment));
  }
  const std::string table = Trim(assignment.substr(0, dot));
  const std::string name = Trim(assignment.substr(dot + 1, eq - dot - 1));
  const std::string text = Trim(assignment.substr(eq + 1));
  if (table == "sweep") {
    OverrideSweep(sweep, name, text, where);
    return;
  }
  const KeySpec* spec = FindKey(table, name);
  if (spec == nullptr) {
    const std::string valid = KeysOfTable(table);
    Fail(where, table + "." + name, text,
         valid.empty() ? "unknown table; valid tables: " + TableNames()
                       : "unknown key; valid keys of [" + table + "]: " + valid);
  }
  Value value = text;
  try {
    const toml::table parsed = toml::parse("v = " + text);
    if (auto d = parsed["v"].value_exact<double>())
      value = *d;
    else if (auto i = parsed["v"].value_exact<std::int64_t>())
      value = static_cast<double>(*i);
    else if (auto s = parsed["v"].value_exact<std::string>())
      value = *s;
  } catch (const toml::parse_error&) {
    // Not a TOML value: a bare string such as planar, or a number TOML cannot hold.
    char* end = nullptr;
    const double number = std::strtod(text.c_str(), &end);
    if (!text.empty() && end == text.c_str() + text.size() && std::isinf(number)) {
      Fail(where, spec->FullName(), text,
           "beyond the range of a double (magnitude up to 1.8e308); expected " + spec->valid);
    }
  }
  Apply(scenario, *spec, value, where);
}

/// Checks that involve several keys.
void ValidateTogether(const Scenario& s, const std::string& source) {
  const double ratio = s.drive.tau_s / s.cosim.step_s;
  if (std::fabs(ratio - std::round(ratio)) > 1e-9 * std::max(1.0, ratio) || std::round(ratio) < 1) {
    Fail(source, "model.tau / cosim.step",
         fmt::format("{} / {} = {}", s.drive.tau_s, s.cosim.step_s, ratio),
         "must be a whole number >= 1 (choose step = tau / n)");
  }
  if (std::round(ratio) > static_cast<double>(kMaxWindowSteps)) {
    Fail(source, "model.tau / cosim.step",
         fmt::format("{} / {} = {}", s.drive.tau_s, s.cosim.step_s, ratio),
         fmt::format("at most {} (the left leg's history travels in one waveform sample)",
                     kMaxWindowSteps));
  }
  const double steps = s.cosim.t_end_s / s.cosim.step_s;
  if (std::fabs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps)) {
    Fail(source, "cosim.t_end / cosim.step",
         fmt::format("{} / {} = {}", s.cosim.t_end_s, s.cosim.step_s, steps),
         "must be a whole number of steps");
  }
  if (s.cosim.extrapolation_order != 0 && s.cosim.scheme != CosimScheme::kJacobi) {
    Fail(source, "cosim.extrapolation", fmt::format("{}", s.cosim.extrapolation_order),
         "applies to cosim.scheme = \"jacobi\" only (waveform iteration interpolates its "
         "inputs); set cosim.scheme = \"jacobi\" or leave cosim.extrapolation at 0");
  }
  if (steps > 1e9) {
    Fail(source, "cosim.t_end / cosim.step", fmt::format("{}", steps), "at most 1e9 steps");
  }
  if (s.cosim.checkpoint_every % s.WindowSteps() != 0) {
    Fail(source, "cosim.checkpoint_every", fmt::format("{}", s.cosim.checkpoint_every),
         fmt::format("must be a multiple of the window, {} steps (window starts are the only "
                     "exact restart points); 0 checkpoints every window",
                     s.WindowSteps()));
  }
}

Scenario FromTable(const toml::table& root, const std::string& source,
                   const std::vector<std::string>& overrides) {
  Scenario scenario;
  toml::table sweep;  // the file's [sweep] with the --set sweep.* overrides, applied last
  for (auto&& [table_name, table_node] : root) {
    const std::string table(table_name.str());
    const toml::table* table_value = table_node.as_table();
    if (table == "sweep" && table_value != nullptr) {
      sweep = *table_value;
      continue;
    }
    if (table_value == nullptr || KeysOfTable(table).empty()) {
      Fail(source, table, "...", "unknown table; valid tables: " + TableNames());
    }
    for (auto&& [key_name, node] : *table_value) {
      const std::string name(key_name.str());
      const KeySpec* spec = FindKey(table, name);
      if (spec == nullptr) {
        Fail(source, table + "." + name, ShowNode(node),
             "unknown key; valid keys of [" + table + "]: " + KeysOfTable(table));
      }
      Apply(scenario, *spec, FromToml(node, *spec, source), source);
    }
  }
  std::string sweep_overrides;
  for (const std::string& assignment : overrides) {
    ApplyOverride(scenario, sweep, assignment, source);
    if (Trim(assignment).rfind("sweep", 0) == 0) sweep_overrides += " --set " + assignment;
  }
  // c_right defaults to c / 2 (the paper's c/2) unless given in the file or by --set.
  const bool right_gain_given =
      root["model"]["c_right"] ||
      std::any_of(overrides.begin(), overrides.end(), [](const std::string& o) {
        std::string key = o.substr(0, o.find('='));
        std::erase_if(key, [](char c) { return c == ' ' || c == '\t'; });
        return key == "model.c_right";
      });
  if (!right_gain_given) scenario.right_drive_gain = scenario.left_drive_gain / 2.0;
  if (scenario.name.empty()) scenario.name = std::filesystem::path(source).stem().string();
  ValidateTogether(scenario, source);
  if (!sweep.empty()) {
    ApplySweep(scenario, sweep,
               sweep_overrides.empty() ? source : source + " (" + sweep_overrides.substr(1) + ")");
  }
  return scenario;
}

std::string HexOf(const unsigned char* digest, unsigned length) {
  std::string hex;
  for (unsigned i = 0; i < length; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

std::string Sha256(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned length = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
  return HexOf(digest, length);
}

}  // namespace

Scenario ParseScenario(const std::string& toml_text, const std::string& source,
                       const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& error) {
    throw ConfigError(fmt::format("{}:{}:{}: malformed TOML: {}", source, error.source().begin.line,
                                  error.source().begin.column, error.description()));
  }
  return FromTable(root, source, overrides);
}

Scenario LoadScenario(const std::filesystem::path& file,
                      const std::vector<std::string>& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file)) {
    throw ConfigError(fmt::format(
        "{}: cannot read the scenario file ({}); expected a TOML file such "
        "as scenarios/paper.toml",
        file.string(), std::filesystem::exists(file) ? "not readable" : "no such file"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParseScenario(text.str(), file.string(), overrides);
}

Scenario SweepPoint(const Scenario& sweep, std::size_t index) {
  Scenario point = sweep;
  point.sweep.reset();
  const auto dot = sweep.sweep->key.find('.');
  const KeySpec* spec = FindKey(sweep.sweep->key.substr(0, dot), sweep.sweep->key.substr(dot + 1));
  Apply(point, *spec, sweep.sweep->values.at(index), sweep.name + " [sweep]");
  point.name = fmt::format("{}_{}_{}", sweep.name, spec->name, sweep.sweep->values[index]);
  ValidateTogether(point, sweep.name + " [sweep]");
  return point;
}

std::string ScenarioToJson(const Scenario& scenario) {
  nlohmann::ordered_json json;
  for (const KeySpec& key : Keys()) {
    if (key.FullName() == "scenario.description") continue;
    const Value value = key.get(scenario);
    if (const auto* d = std::get_if<double>(&value)) {
      // Counts are written as the whole numbers they are (30, not 30.0).
      static const std::array<std::string, 4> kWholeKeys = {
          "cosim.window", "cosim.max_iterations", "cosim.checkpoint_every", "cosim.extrapolation"};
      if (std::find(kWholeKeys.begin(), kWholeKeys.end(), key.FullName()) != kWholeKeys.end()) {
        json[key.table][key.name] = static_cast<std::int64_t>(*d);
      } else {
        json[key.table][key.name] = *d;
      }
    } else {
      json[key.table][key.name] = std::get<std::string>(value);
    }
  }
  if (scenario.sweep) {
    json["sweep"] = {{"key", scenario.sweep->key},
                     {"values", scenario.sweep->values},
                     {"figure", scenario.sweep->figure}};
  }
  return json.dump();
}

Scenario ScenarioFromJson(const std::string& text, const std::string& source) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {
    throw ConfigError(source + ": malformed scenario JSON: " + error.what());
  }
  Scenario scenario;
  for (const KeySpec& key : Keys()) {
    if (!json.contains(key.table) || !json[key.table].contains(key.name)) continue;
    const auto& node = json[key.table][key.name];
    if (node.is_number()) {
      Apply(scenario, key, node.get<double>(), source);
    } else if (node.is_string()) {
      Apply(scenario, key, node.get<std::string>(), source);
    } else {
      Fail(source, key.FullName(), node.dump(), "expected " + key.valid);
    }
  }
  if (json.contains("sweep")) {
    Sweep sweep;
    sweep.key = json["sweep"].value("key", "");
    sweep.values = json["sweep"].value("values", std::vector<double>{});
    sweep.figure = json["sweep"].value("figure", "");
    scenario.sweep = sweep;
  }
  ValidateTogether(scenario, source);
  return scenario;
}

std::string ScenarioHash(const Scenario& scenario) { return Sha256(ScenarioToJson(scenario)); }

std::string Sha256OfFile(const std::filesystem::path& file) {
  // Streamed: an hour's trajectory.csv is over 600 MB, and the memory of a run must not grow
  // with its length.
  std::ifstream in(file, std::ios::binary);
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(),
                                                                        &EVP_MD_CTX_free);
  EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr);
  std::vector<char> chunk(1 << 16);
  while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0) {
    EVP_DigestUpdate(context.get(), chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned length = 0;
  EVP_DigestFinal_ex(context.get(), digest, &length);
  return HexOf(digest, length);
}

bool ScenarioFileSetsNoKey(const std::filesystem::path& file) {
  try {
    const toml::table root = toml::parse_file(file.string());
    bool any = false;
    root.for_each([&any](auto&& node) {
      if constexpr (toml::is_table<decltype(node)>) {
        if (!node.empty()) any = true;
      } else {
        any = true;
      }
    });
    return !any;
  } catch (const toml::parse_error&) {
    return false;
  }
}

std::string ScenarioDescription(const std::filesystem::path& file) {
  try {
    const toml::table root = toml::parse_file(file.string());
    return root["scenario"]["description"].value_or<std::string>("");
  } catch (const toml::parse_error& error) {
    throw ConfigError(fmt::format("{}: malformed TOML: {}", file.string(), error.description()));
  }
}

std::string ValidKeysList() {
  std::string list;
  for (const KeySpec& key : Keys()) list += (list.empty() ? "" : ", ") + key.FullName();
  return list;
}

}  // namespace kneecosim
