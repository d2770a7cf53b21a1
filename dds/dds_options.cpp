#include "dds/dds_options.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>

#include "idl/kneecosim.h"
#include "model/errors.h"

namespace kneecosim {

static_assert(kProtocolVersion == WIRE_PROTOCOL_VERSION,
              "kProtocolVersion must equal WIRE_PROTOCOL_VERSION of idl/kneecosim.idl");

DdsTransport ParseDdsTransport(const std::string& name) {
  if (name == "default") return DdsTransport::kDefault;
  if (name == "shm") return DdsTransport::kShm;
  if (name == "udp") return DdsTransport::kUdp;
  throw ConfigError(
      fmt::format("--dds-transport {}: unknown transport; valid: default, shm, udp", name));
}

std::string DdsTransportName(DdsTransport transport) {
  switch (transport) {
    case DdsTransport::kDefault:
      return "default";
    case DdsTransport::kShm:
      return "shm";
    case DdsTransport::kUdp:
      return "udp";
  }
  return "unknown";
}

std::string BuildId() { return KNEECOSIM_BUILD_ID; }

void ValidateRunId(const std::string& run_id) {
  const bool valid_characters = std::all_of(run_id.begin(), run_id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
  if (run_id.empty() || run_id.size() > kMaxRunIdLength || !valid_characters) {
    throw ConfigError(fmt::format(
        "--run-id '{}': a run id is 1 to {} characters of letters, digits, '.', '_' and '-'",
        run_id, kMaxRunIdLength));
  }
}

std::string MakeRunId() {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) host = {'h', 'o', 's', 't'};
  std::string host_name = host.data();
  for (char& c : host_name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '-';
  }
  host_name = host_name.substr(0, 32);
  const auto micros = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  return fmt::format("{}-{}-{:x}", host_name, getpid(), micros);
}

}  // namespace kneecosim
