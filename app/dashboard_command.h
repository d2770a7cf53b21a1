#pragma once
/// @file
/// `kneecosim dashboard`: a web page that shows every run on a DDS domain live
/// (docs/dashboard.md). The HTTP side: cpp-httplib serves the page (web/) and pushes the
/// observer's snapshots (watch/dashboard_observer.h) with Server-Sent Events. GET only:
/// nothing on the page changes anything.

#include <CLI/CLI.hpp>
#include <functional>

namespace kneecosim {

/// Adds the `dashboard` subcommand to `app`; when a command line selects it, parsing sets
/// `action` to the function that runs it (as AddInspectCommands). `action` must outlive the
/// parse.
void AddDashboardCommand(CLI::App& app, std::function<int()>& action);

}  // namespace kneecosim
