#include "dds/dds_options.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>

#include "idl/kneecosim.h"
#include "model/errors.h"
#include "security/security.h"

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

std::vector<std::string> DdsTransportChoices() { return {"udp", "default", "shm"}; }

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

DiscoveryServerAddress ParseDiscoveryServer(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return ConfigError(fmt::format(
        "--discovery-server {}: {}; expected HOST:PORT, e.g. 10.0.0.5:11811 or localhost:11811",
        text, why));
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) throw bad("no port");
  DiscoveryServerAddress address;
  address.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (address.host.empty()) throw bad("no host");
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      std::stoi(port) < 1 || std::stoi(port) > 65535) {
    throw bad(fmt::format("port '{}' is not a number in 1..65535", port));
  }
  address.port = static_cast<std::uint16_t>(std::stoi(port));
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (const int error = getaddrinfo(address.host.c_str(), nullptr, &hints, &found);
      error != 0 || found == nullptr) {
    throw bad(fmt::format("host '{}' does not resolve to an IPv4 address ({})", address.host,
                          gai_strerror(error)));
  }
  std::array<char, INET_ADDRSTRLEN> ip{};
  inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr, ip.data(),
            ip.size());
  freeaddrinfo(found);
  address.ipv4 = ip.data();
  return address;
}

void ValidateSecurityOptions(const DdsOptions& options) {
  if (options.security_dir.empty()) return;
  if (!options.discovery_server.empty()) {
    // Measured with Fast DDS 2.9.1: a Discovery Server with secured participants aborts
    // (assertion `receiving_list.size() > 0' in SecurityManager::encode_rtps_message).
    throw ConfigError(fmt::format(
        "--security {} with --discovery-server {}: Fast DDS 2.9's Discovery Server does not work "
        "with DDS Security (it aborts); use --security with multicast discovery, or "
        "--discovery-server without --security",
        options.security_dir, options.discovery_server));
  }
  security::ValidateSecurityDir(options.security_dir, options.identity);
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
