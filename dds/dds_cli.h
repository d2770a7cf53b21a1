#pragma once
/// @file
/// The command-line options every kneecosim DDS executable shares for multi-host runs
/// (README.md, "Running on several machines"): `--security DIR` and `--discovery-server HOST:PORT`.

#include <CLI/CLI.hpp>
#include <string>

#include "dds/dds_options.h"

namespace kneecosim {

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
