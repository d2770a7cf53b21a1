#pragma once
/// @file
/// The command-line options every kneecosim DDS executable shares for multi-host runs
/// (README.md, "Running on several machines"): `--security DIR` and `--discovery-server HOST:PORT`.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "dds/dds_options.h"

namespace kneecosim {

/// A bound as people write it: 0, 232, 0.5 (not 0.000000 or 308 digits).
inline std::string HumanNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

/// An option check: a finite number > `bound` (`inclusive`: >= `bound`). Its messages say which
/// of the two failed: "'abc' is not a number" or "-1 is not > 0".
inline CLI::Validator NumberAbove(double bound, bool inclusive = false) {
  const std::string valid =
      fmt::format("a number {} {}", inclusive ? ">=" : ">", HumanNumber(bound));
  return CLI::Validator(
      [bound, inclusive, valid](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
          return fmt::format("'{}' is not a number; expected {}", text, valid);
        }
        if (inclusive ? value >= bound : value > bound) return {};
        return fmt::format("{} is out of range; expected {}", text, valid);
      },
      inclusive ? "NUMBER>=" + HumanNumber(bound) : "NUMBER>" + HumanNumber(bound));
}

/// An option check: a whole number from `low` to `high` (inclusive; no upper bound by default).
inline CLI::Validator WholeNumberIn(std::int64_t low,
                                    std::int64_t high = std::numeric_limits<std::int64_t>::max()) {
  const std::string valid = high == std::numeric_limits<std::int64_t>::max()
                                ? fmt::format("a whole number >= {}", low)
                                : fmt::format("a whole number from {} to {}", low, high);
  return CLI::Validator(
      [low, high, valid](std::string& text) -> std::string {
        std::int64_t value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
          return fmt::format("'{}' is not a whole number; expected {}", text, valid);
        }
        if (value < low || value > high) {
          return fmt::format("{} is out of range; expected {}", text, valid);
        }
        return {};
      },
      "INT");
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
