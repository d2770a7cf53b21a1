#pragma once
/// @file
/// `kneecosim topics | echo | hz | record`: watch a running co-simulation from another terminal
/// or host (watch/inspect.h, docs/inspection.md). Every command takes `--domain N` and
/// `--dds-transport udp|default|shm` like the co-simulation's executables.

#include <CLI/CLI.hpp>
#include <functional>

namespace kneecosim {

/// Adds the `topics`, `echo`, `hz` and `record` subcommands to `app`. When a command line
/// selects one, parsing sets `action` to the function that runs it; main calls `action()` inside
/// its usual error handling (ConfigError -> exit 2) and returns the result as the exit status.
/// `action` must outlive the parse.
void AddInspectCommands(CLI::App& app, std::function<int()>& action);

}  // namespace kneecosim
