// `kneecosim security init`: the command-line face of security/security.h.

#include "app/security_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "process/dds_cli.h"
#include "security/security.h"

namespace kneecosim {
namespace {

struct InitOptions {
  std::string dir;
  int validity_days = security::kDefaultValidityDays;
};

int RunInit(const InitOptions& options) {
  const std::vector<security::WrittenFile> files =
      security::InitSecurityDir(options.dir, options.validity_days);
  fmt::print("security init: wrote {} files to {} (valid {} days)\n", files.size(), options.dir,
             options.validity_days);
  std::size_t width = 0;
  for (const security::WrittenFile& file : files) {
    width = std::max(width, file.path.string().size());
  }
  for (const security::WrittenFile& file : files) {
    fmt::print("  {:<{}}  {}\n", file.path.string(), width, file.description);
  }
  return 0;
}

}  // namespace

void AddSecurityCommand(CLI::App& app, std::function<int()>& action) {
  CLI::App* security = app.add_subcommand(
      "security", "DDS Security: certificates, governance and permissions for the participants");
  security->require_subcommand(1);
  // Shared by the option bindings (filled while parsing) and the action (run after it).
  const auto options = std::make_shared<InitOptions>();
  CLI::App* init = security->add_subcommand(
      "init",
      "Create a new folder with a CA, a certificate and key per identity (left_leg, right_leg, "
      "crank, orchestrator, observer) and the signed governance and permissions");
  init->add_option("dir", options->dir, "New folder to create (must not exist)")->required();
  init->add_option("--validity-days", options->validity_days,
                   fmt::format("Validity of the certificates and permissions in days (default {})",
                               security::kDefaultValidityDays))
      ->check(WholeNumberIn(1, 36500));
  init->callback([options, &action] { action = [options] { return RunInit(*options); }; });
}

}  // namespace kneecosim
