#pragma once
/// @file
/// Fast DDS Discovery Server for kneecosim (docs/multihost.md): discovery
/// without multicast. A server is one DomainParticipant of the SERVER discovery protocol with the
/// well-known GUID prefix of server id 0 (44.53.00.5f.45.50.52.4f.53.49.4d.41, the prefix
/// `fast-discovery-server -i 0` uses), listening on one UDPv4 address and port; every kneecosim
/// process given
/// `--discovery-server HOST:PORT` is its CLIENT. No Fast DDS types here.

#include <chrono>
#include <memory>
#include <string>

#include "dds/dds_options.h"

namespace kneecosim {

/// How often a client pings its server (and checks endpoint matching) and how often the server
/// syncs, until everything is matched. Fast DDS's default 450 ms makes discovery take about 1 s
/// (measured); 50 ms makes it well under that (docs/multihost.md has the
/// figures).
inline constexpr std::chrono::milliseconds kDiscoverySyncPeriod{50};

/// An in-process Discovery Server (server id 0) on `listen.ipv4`:`listen.port` with
/// kDiscoverySyncPeriod. With `options.security_dir` it authenticates as `options.identity`
/// (use "observer": it may publish nothing). Runs on Fast DDS threads until destroyed.
class DiscoveryServer {
 public:
  DiscoveryServer(const DiscoveryServerAddress& listen, const DdsOptions& options);
  ~DiscoveryServer();
  DiscoveryServer(const DiscoveryServer&) = delete;
  DiscoveryServer& operator=(const DiscoveryServer&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneecosim
