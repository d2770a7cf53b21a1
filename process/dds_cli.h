#pragma once
/// @file
/// The command-line options every kneecosim DDS executable shares for multi-host runs
/// (docs/multihost.md): `--security DIR` and `--discovery-server HOST:PORT`.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "dds/dds_options.h"

namespace kneecosim {

/// A bound as people write it: 0, 232, 0.5 (not 0.000000 or 308 digits).
inline std::string HumanNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

/// A value as a message shows it: '' for an empty one.
inline std::string ShownValue(const std::string& text) { return text.empty() ? "''" : text; }

/// The one check of every numeric option of every kneecosim command (tests/integration/
/// options_test.py feeds NaN, infinities, garbage and out-of-range values to each of them): a
/// finite number > `bound` (`inclusive`: >= `bound`), at most `high`. CLI11 names the option, so
/// a refusal reads "--pace: 'nan' is not a number; expected a finite number > 0". The type name
/// (NUMBER>0, NUMBER>=0, NUMBER:0..1e+06 in --help) is what that test reads the bounds from.
inline CLI::Validator NumberAbove(double bound, bool inclusive = false,
                                  double high = std::numeric_limits<double>::max()) {
  const bool bounded = high < std::numeric_limits<double>::max();
  const std::string valid =
      bounded ? fmt::format("a finite number {} {} and <= {}", inclusive ? ">=" : ">",
                            HumanNumber(bound), HumanNumber(high))
              : fmt::format("a finite number {} {}", inclusive ? ">=" : ">", HumanNumber(bound));
  const std::string type = fmt::format("NUMBER{}{}{}", inclusive ? ">=" : ">", HumanNumber(bound),
                                       bounded ? "<=" + HumanNumber(high) : "");
  return CLI::Validator(
      [bound, inclusive, high, valid](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || std::isnan(value)) {
          return fmt::format("{}: not a number; expected {}", ShownValue(text), valid);
        }
        if (!std::isfinite(value)) {
          return fmt::format("{}: not finite; expected {}", ShownValue(text), valid);
        }
        if ((inclusive ? value >= bound : value > bound) && value <= high) return {};
        return fmt::format("{}: out of range; expected {}", text, valid);
      },
      type);
}

/// The same for whole numbers: from `low` to `high` (inclusive; no upper bound by default).
/// Type name WHOLE>=0 or WHOLE:0..232.
inline CLI::Validator WholeNumberIn(std::int64_t low,
                                    std::int64_t high = std::numeric_limits<std::int64_t>::max()) {
  const bool bounded = high != std::numeric_limits<std::int64_t>::max();
  const std::string valid = bounded ? fmt::format("a whole number from {} to {}", low, high)
                                    : fmt::format("a whole number >= {}", low);
  return CLI::Validator(
      [low, high, valid](std::string& text) -> std::string {
        std::int64_t value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || error == std::errc::invalid_argument ||
            end != text.data() + text.size()) {
          return fmt::format("{}: not a whole number; expected {}", ShownValue(text), valid);
        }
        if (error != std::errc() || value < low || value > high) {
          return fmt::format("{}: out of range; expected {}", text, valid);
        }
        return {};
      },
      bounded ? fmt::format("WHOLE:{}..{}", low, high) : fmt::format("WHOLE>={}", low));
}

/// The check of every option with a fixed set of values: "fast: not a choice; expected one of
/// cosim, monolithic". Type name CHOICE:cosim|monolithic.
inline CLI::Validator OneOf(const std::vector<std::string>& choices) {
  const std::string valid = fmt::format("one of {}", fmt::join(choices, ", "));
  return CLI::Validator(
      [choices, valid](std::string& text) -> std::string {
        if (std::find(choices.begin(), choices.end(), text) != choices.end()) return {};
        return fmt::format("{}: not a choice; expected {}", ShownValue(text), valid);
      },
      fmt::format("CHOICE:{}", fmt::join(choices, "|")));
}

/// A CLI11 parse error in the project's one-line form. A refusal of one of the checks above,
/// "--pace: nan: not a number; expected ...", reads "--pace nan: not a number; expected ...".
inline std::string DescribeOptionError(const CLI::ParseError& error) {
  std::string text = error.what();
  if (dynamic_cast<const CLI::ValidationError*>(&error) != nullptr) {
    const auto first = text.find(": ");
    const auto second = first == std::string::npos ? first : text.find(": ", first + 2);
    if (second != std::string::npos)
      text.erase(first, 1);  // "--pace: nan: ..." -> "--pace nan: ..."
  }
  return text;
}

/// A parse error of `program`'s command line as one line on stderr, exit status 2 (--help and
/// --version print and return 0).
inline int ReportParseError(const CLI::App& app, const CLI::ParseError& error,
                            const std::string& program) {
  if (error.get_exit_code() == 0) return app.exit(error);
  fmt::print(stderr, "{}: {} ({} --help)\n", program, DescribeOptionError(error), program);
  return 2;
}

/// Adds --security DIR and --discovery-server HOST:PORT (filling `options`) to `app`.
inline void AddMultihostOptions(CLI::App& app, DdsOptions& options) {
  app.add_option("--security", options.security_dir,
                 "DDS Security folder from `kneecosim security init DIR`: authentication, access "
                 "control and encryption (every process of the run needs it)");
  app.add_option("--discovery-server", options.discovery_server,
                 "HOST:PORT of a Fast DDS Discovery Server (server id 0, e.g. "
                 "`fast-discovery-server -i 0 -l HOST -p PORT`): discovery without multicast");
}

/// Checks what AddMultihostOptions filled (after parsing, with options.identity set): throws
/// ConfigError naming a bad HOST:PORT or the first missing file of the security folder.
inline void ValidateMultihostOptions(const DdsOptions& options) {
  if (!options.discovery_server.empty()) ParseDiscoveryServer(options.discovery_server);
  ValidateSecurityOptions(options);
}

}  // namespace kneecosim
