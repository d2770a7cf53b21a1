// kneecosim-inspect-test: `kneecosim topics | echo | hz | record` alone (app/inspect_commands.h),
// so that tests/inspect can run the commands before and independently of app/main.cpp. Same
// error handling and exit statuses as kneecosim: 0 ok, 1 failure, 2 bad input.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <functional>

#include "app/inspect_commands.h"
#include "model/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"kneecosim inspection commands (test driver)"};
  app.require_subcommand(1);
  std::function<int()> action;
  kneecosim::AddInspectCommands(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);
    fmt::print(stderr, "kneecosim: {} (see kneecosim --help)\n", error.what());
    return 2;
  }
  try {
    return action ? action() : 0;
  } catch (const kneecosim::ConfigError& error) {
    fmt::print(stderr, "kneecosim: {}\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    fmt::print(stderr, "kneecosim: {}\n", error.what());
    return 1;
  }
}
