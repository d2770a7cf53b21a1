#pragma once
/// @file
/// `kneecosim security init DIR [--validity-days N]`: creates the DDS Security folder DIR (a CA,
/// a certificate and key per identity, signed governance and permissions; security/security.h)
/// and prints every file it wrote. An existing DIR is refused (ConfigError, exit status 2).

#include <CLI/CLI.hpp>
#include <functional>

namespace kneecosim {

/// Adds the `security` subcommand (with its `init` subcommand) to `app`. When a command line
/// selects it, parsing sets `action` to the function that runs it; main calls `action()` inside
/// its usual error handling and returns the result as the exit status. `action` must outlive
/// the parse.
void AddSecurityCommand(CLI::App& app, std::function<int()>& action);

}  // namespace kneecosim
