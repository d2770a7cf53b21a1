#pragma once
/// @file
/// What every kneecosim DDS process is told on its command line, and the identity a build
/// announces to the others (protocol version, build id). No Fast DDS types here: everything
/// that includes fastdds/ stays inside dds/*.cpp and dds/bus.h.

#include <cstdint>
#include <string>
#include <vector>

namespace kneecosim {

/// Which Fast DDS transports a process uses.
enum class DdsTransport {
  kDefault,  ///< Fast DDS defaults: shared memory + UDPv4, data-sharing for bounded types
  kShm,      ///< shared-memory transport only (builtin transports and data-sharing off)
  kUdp,      ///< UDPv4 only (shared memory and data-sharing off)
};

/// "default", "shm" or "udp" -> DdsTransport; ConfigError naming the valid choices otherwise.
DdsTransport ParseDdsTransport(const std::string& name);
/// DdsTransport -> "default", "shm" or "udp".
std::string DdsTransportName(DdsTransport transport);

/// What every kneecosim executable uses without --dds-transport: UDPv4 only. Not Fast DDS's
/// defaults: a process killed with kill -9 while it holds a shared-memory port's lock leaves it
/// taken, and the port's owner goes deaf (docs/faults.md#shared-memory); UDP has no such lock and
/// measured faster than the defaults here (docs/benchmarks.md).
inline constexpr const char* kDefaultDdsTransport = "udp";
/// The --dds-transport choices ("udp", "default", "shm") and help text of every executable.
std::vector<std::string> DdsTransportChoices();
inline constexpr const char* kDdsTransportHelp =
    "udp (the default): UDPv4 only; default: Fast DDS defaults (shared memory + UDPv4, "
    "data-sharing); shm: shared memory only. With shared memory, a process killed with kill -9 "
    "can leave a lock taken that deafens its peers";

/// Options of one DDS process (participant or orchestrator).
struct DdsOptions {
  int domain_id = 0;
  DdsTransport transport = DdsTransport::kUdp;
  /// Orchestrator: this run's id. Participant: the run to join ("" joins the run of whichever
  /// orchestrator acknowledges it first).
  std::string run_id;
  /// Orchestrator: how long to wait for the three participants. Participant: how long to wait
  /// for an orchestrator to acknowledge it, send the configuration and start the run.
  double join_timeout_s = 10.0;
  /// Longest wait for the inputs of one step (participant) or one trajectory row (orchestrator).
  double step_timeout_s = 10.0;
  /// Orchestrator: at most this many simulated seconds per wall second (0: as fast as it goes).
  double pace = 0.0;
  /// Orchestrator: participants lost during a run that may be replaced (docs/faults.md); every
  /// participant then rolls back to the last restart point. 0: a lost participant aborts the run.
  int restarts = 3;
  /// Orchestrator: how long to wait for a lost participant's replacement before aborting.
  double rejoin_timeout_s = 10.0;
  /// DDS Security folder (`kneecosim security init DIR`); empty: security off. With it, the
  /// process authenticates as `identity`, its topics are access-controlled and every RTPS
  /// message is encrypted; data-sharing is off (it would hand samples over unencrypted).
  std::string security_dir;
  /// The certificate this process uses with security_dir: the role name for participants,
  /// "orchestrator" for the orchestrator, "observer" for passive tools.
  std::string identity;
  /// Fast DDS Discovery Server "HOST:PORT" (docs/multihost.md); empty:
  /// multicast discovery (SIMPLE). With it, this process is a discovery CLIENT of that server
  /// (server id 0).
  std::string discovery_server;
  /// With discovery_server: SUPER_CLIENT (sees every participant, for tools) instead of CLIENT.
  bool discovery_super_client = false;
  /// `kneecosim run --quiet`: only errors on the output (the orchestrator: and the output paths).
  bool quiet = false;
};

/// A Discovery Server address: IPv4 address (resolved) and UDP port.
struct DiscoveryServerAddress {
  std::string host;        ///< as given
  std::string ipv4;        ///< dotted quad
  std::uint16_t port = 0;  ///< 1..65535
};

/// "HOST:PORT" (HOST an IPv4 address or a name that resolves to one) -> DiscoveryServerAddress;
/// ConfigError naming the value and the expected form otherwise.
DiscoveryServerAddress ParseDiscoveryServer(const std::string& text);

/// Throws ConfigError unless `dir` is a complete security folder for `identity` (see
/// security::ValidateSecurityDir); no-op when `dir` is empty.
void ValidateSecurityOptions(const DdsOptions& options);

/// The port `kneecosim run --discovery-server auto` serves on: kAutoDiscoveryServerBasePort +
/// domain id, on 127.0.0.1.
inline constexpr int kAutoDiscoveryServerBasePort = 11900;

/// Version of the wire protocol (equals WIRE_PROTOCOL_VERSION in idl/kneecosim.idl).
inline constexpr std::uint32_t kProtocolVersion = 3;

/// Identifies the build (kneecosim version, git commit, IDL hash): the orchestrator refuses a
/// participant of another build, whose numbers could differ in the last bit.
std::string BuildId();

/// Longest run id: the wire carries it in a char[64], NUL terminated.
inline constexpr std::size_t kMaxRunIdLength = 63;

/// Throws ConfigError unless `run_id` is 1..63 characters of [A-Za-z0-9._-].
void ValidateRunId(const std::string& run_id);

/// A run id unique on this host and domain: <host>-<pid>-<microseconds since epoch, hex>.
std::string MakeRunId();

}  // namespace kneecosim
