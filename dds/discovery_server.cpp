#include "dds/discovery_server.h"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "model/errors.h"
#include "security/security.h"

namespace kneecosim {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

struct DiscoveryServer::Impl {
  fdds::DomainParticipant* participant = nullptr;
};

DiscoveryServer::DiscoveryServer(const DiscoveryServerAddress& listen, const DdsOptions& options)
    : impl_(std::make_unique<Impl>()) {
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name("kneecosim-discovery-server");
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = rtps::DiscoveryProtocol_t::SERVER;
  const double sync_s = static_cast<double>(kDiscoverySyncPeriod.count()) / 1000.0;
  discovery.discoveryServer_client_syncperiod = eprosima::fastrtps::Duration_t(sync_s);
  discovery.leaseDuration = eprosima::fastrtps::Duration_t(1.2);
  discovery.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0.25);
  std::istringstream(rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX) >> qos.wire_protocol().prefix;
  rtps::Locator_t locator;
  rtps::IPLocator::setIPv4(locator, listen.ipv4);
  locator.port = listen.port;
  qos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(locator);
  // UDP only: the clients may be on other hosts.
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(
      std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  if (!options.security_dir.empty()) {
    security::ValidateSecurityDir(options.security_dir, options.identity);
    for (const auto& [name, value] :
         security::SecurityProperties(options.security_dir, options.identity)) {
      qos.properties().properties().emplace_back(name, value);
    }
  }
  impl_->participant = fdds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<fdds::DomainId_t>(options.domain_id), qos);
  if (impl_->participant == nullptr) {
    throw ProtocolError(fmt::format(
        "cannot start a Discovery Server on {}:{} (UDP port in use? the address not on this "
        "host?)",
        listen.ipv4, listen.port));
  }
}

DiscoveryServer::~DiscoveryServer() {
  impl_->participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

}  // namespace kneecosim
