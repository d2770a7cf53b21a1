#pragma once
/// @file
/// `kneecosim animate RUN_DIR [--format mp4|gif] [--out FILE]`: the stick-figure animation of a
/// finished run at real time (tools/kneecosim_plot.py draws the frames with matplotlib, ffmpeg
/// encodes them). The run folder is checked here first: bad input is one line, exit status 2,
/// and nothing written.

#include <CLI/CLI.hpp>
#include <functional>

namespace kneecosim {

/// Adds the `animate` subcommand to `app`; parsing sets `action` to the function that runs it
/// (as AddSecurityCommand does). `action` must outlive the parse.
void AddAnimateCommand(CLI::App& app, std::function<int()>& action);

}  // namespace kneecosim
