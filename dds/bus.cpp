#include "dds/bus.h"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>

#include "dds/discovery_server.h"
#include "security/security.h"

namespace kneecosim::dds_internal {

namespace {

eprosima::fastrtps::Duration_t ToDuration(std::chrono::milliseconds duration) {
  return eprosima::fastrtps::Duration_t(static_cast<double>(duration.count()) / 1000.0);
}

/// What Domain puts in its participant user data, so that others can tell which process a
/// discovered participant is: "kneecosim host=<host> pid=<pid>".
std::string UserDataText(const std::string& host, std::int64_t pid) {
  return fmt::format("kneecosim host={} pid={}", host, pid);
}

/// Makes `qos` a Discovery Server client (or super client) of server id 0 at `server`.
void ConfigureDiscoveryClient(fdds::DomainParticipantQos& qos, const DiscoveryServerAddress& server,
                              bool super_client) {
  namespace rtps = eprosima::fastrtps::rtps;
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol =
      super_client ? rtps::DiscoveryProtocol_t::SUPER_CLIENT : rtps::DiscoveryProtocol_t::CLIENT;
  discovery.discoveryServer_client_syncperiod = ToDuration(kDiscoverySyncPeriod);
  // Measurement hook (docs/multihost.md): KNEECOSIM_DISCOVERY_SYNC_MS=450
  // gives Fast DDS's default.
  if (const char* sync = std::getenv("KNEECOSIM_DISCOVERY_SYNC_MS"); sync != nullptr) {
    discovery.discoveryServer_client_syncperiod =
        ToDuration(std::chrono::milliseconds(std::max(1, std::atoi(sync))));
  }
  eprosima::fastdds::rtps::RemoteServerAttributes remote;
  remote.ReadguidPrefix(eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX);
  rtps::Locator_t locator;
  rtps::IPLocator::setIPv4(locator, server.ipv4);
  locator.port = server.port;
  remote.metatrafficUnicastLocatorList.push_back(locator);
  discovery.m_DiscoveryServers.push_back(remote);
}

/// The key of Domain::remote_addresses_.
std::string ProcessKey(const std::string& host, std::int64_t pid) {
  return fmt::format("{} {}", host, pid);
}

}  // namespace

TopicId StateTopic(Role role) {
  switch (role) {
    case Role::kLeftLeg:
      return TopicId::kLeftLegState;
    case Role::kRightLeg:
      return TopicId::kRightLegState;
    case Role::kCrank:
      return TopicId::kCrankState;
  }
  return TopicId::kCrankState;
}

namespace {

/// "left_leg" for kLeftLeg: the name of the one process in `process`.
std::string ProcessName(ProcessSet process) {
  for (std::size_t i = 0; i < topics::kProcessNames.size(); ++i) {
    if (process == (1u << i)) return std::string(topics::kProcessNames[i]);
  }
  return "process";
}

}  // namespace

void Domain::CheckAllowed(const topics::Topic& topic, bool writer) const {
  if (((writer ? topic.writers : topic.readers) & process_) != 0) return;
  throw ProtocolError(fmt::format("DDS: the {} may not {} {} (the topic table, dds/topics.h)",
                                  ProcessName(process_), writer ? "write" : "read", topic.name));
}

std::string RunPartition(const std::string& run_id) {
  return std::string(topics::kRunPartitionPrefix) + run_id;
}

Domain::Domain(const DdsOptions& options, ProcessSet process)
    : Domain(options, "kneecosim-" + ProcessName(process), process) {}

Domain::Domain(const DdsOptions& options, const std::string& participant_name)
    : Domain(options, participant_name, topics::kNobody) {}

Domain::Domain(const DdsOptions& options, const std::string& participant_name, ProcessSet process)
    : domain_id_(options.domain_id), process_(process), transport_(options.transport) {
  // KNEECOSIM_DDS_LOG=1 shows Fast DDS's warnings (default: errors only).
  if (const char* log = std::getenv("KNEECOSIM_DDS_LOG"); log != nullptr && *log == '1') {
    fdds::Log::SetVerbosity(fdds::Log::Kind::Warning);
  }
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name(participant_name);
  switch (transport_) {
    case DdsTransport::kDefault:
      break;
    case DdsTransport::kShm:
      qos.transport().use_builtin_transports = false;
      qos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
      break;
    case DdsTransport::kUdp:
      qos.transport().use_builtin_transports = false;
      qos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
      break;
  }
  // A killed process is noticed when its participant lease expires: its endpoints are unmatched
  // and Reader::WriterLeft() turns true (measured: a 1 s writer liveliness lease alone did not
  // fire for a SIGKILLed writer, and liveliness can blame the wrong process, see
  // ApplyEndpointQos), so the lease is what makes "participants exit within 2 s of losing the
  // orchestrator" hold. Announcing every 150 ms leaves several announcements per lease for a loaded
  // machine.
  qos.wire_protocol().builtin.discovery_config.leaseDuration = ToDuration(kParticipantLease);
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      ToDuration(kParticipantAnnouncement);
  {
    const std::string user_data = UserDataText(LocalHostName(), getpid());
    qos.user_data().data_vec(
        std::vector<eprosima::fastrtps::rtps::octet>(user_data.begin(), user_data.end()));
  }
  if (!options.discovery_server.empty()) {
    if (transport_ == DdsTransport::kShm) {
      throw ConfigError(fmt::format(
          "--discovery-server {} --dds-transport shm: a Discovery Server is reached over UDP; "
          "use --dds-transport default or udp",
          options.discovery_server));
    }
    const DiscoveryServerAddress server = ParseDiscoveryServer(options.discovery_server);
    ConfigureDiscoveryClient(qos, server, options.discovery_super_client);
  }
  if (!options.security_dir.empty()) {
    // Authentication, access control and encryption (security/security.h). Data-sharing hands
    // samples over through shared memory outside RTPS, so it is switched off in WriterQos and
    // ReaderQos; the SHM transport carries whole RTPS messages, which rtps_protection_kind
    // ENCRYPT encrypts like UDP datagrams.
    security::ValidateSecurityDir(options.security_dir, options.identity);
    for (const auto& [name, value] :
         security::SecurityProperties(options.security_dir, options.identity)) {
      qos.properties().properties().emplace_back(name, value);
    }
    secure_ = true;
    identity_ = options.identity;
  }
  participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<fdds::DomainId_t>(domain_id_), qos, &discovery_listener_,
      fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw ProtocolError(fmt::format(
        "DDS: cannot create a participant on domain {} ({}){}", domain_id_,
        DdsTransportName(transport_),
        secure_ ? fmt::format(" with security folder {} as {} (are its certificates from the "
                              "same `security init`, not expired?)",
                              options.security_dir, options.identity)
                : ""));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  // Each run in a partition of its own: a process matches only its own run's endpoints (eight
  // runs on one domain matched each other's 8 x 4 processes, n^2: docs/protocol.md, "One
  // partition per run"). An observer's subscriber reads every partition ("*" matches any
  // named partition; the handshake topics, in the default one, are on subscriber_).
  run_partition_ = process == topics::kObserver ? std::string("*")
                   : options.run_id.empty()     ? std::string(topics::kJoiningPartition)
                                                : RunPartition(options.run_id);
  fdds::PublisherQos run_publisher_qos = fdds::PUBLISHER_QOS_DEFAULT;
  run_publisher_qos.partition().push_back(run_partition_.c_str());
  fdds::SubscriberQos run_subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  run_subscriber_qos.partition().push_back(run_partition_.c_str());
  run_publisher_ = participant_->create_publisher(run_publisher_qos);
  run_subscriber_ = participant_->create_subscriber(run_subscriber_qos);
  if (publisher_ == nullptr || subscriber_ == nullptr || run_publisher_ == nullptr ||
      run_subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    throw ProtocolError("DDS: cannot create a publisher or subscriber");
  }
}

void Domain::JoinRun(const std::string& run_id) {
  const std::string partition = RunPartition(run_id);
  if (partition == run_partition_ || process_ == topics::kObserver) return;
  fdds::PublisherQos publisher_qos = run_publisher_->get_qos();
  publisher_qos.partition().clear();
  publisher_qos.partition().push_back(partition.c_str());
  fdds::SubscriberQos subscriber_qos = run_subscriber_->get_qos();
  subscriber_qos.partition().clear();
  subscriber_qos.partition().push_back(partition.c_str());
  if (run_publisher_->set_qos(publisher_qos) != ReturnCode_t::RETCODE_OK ||
      run_subscriber_->set_qos(subscriber_qos) != ReturnCode_t::RETCODE_OK) {
    throw ProtocolError(
        fmt::format("DDS: cannot move the endpoints to the partition {} of run {}{}", partition,
                    run_id, RefusalHint()));
  }
  run_partition_ = partition;
}

Domain::~Domain() {
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

namespace {

/// What writers and readers of a topic share (DataWriterQos and DataReaderQos name these
/// policies alike): RELIABLE, the durability and the history. Liveliness stays at its default
/// (AUTOMATIC, infinite lease): with a finite lease Fast DDS 2.9 unmatches a writer whose
/// liveliness it believes lost, and it tracks AUTOMATIC liveliness per kind, not per process,
/// so a killed right leg made a crank drop its orchestrator's grant writer (seen in CI).
/// Samples allocated up front per KEEP_ALL endpoint (more are allocated as needed, up to
/// max_samples): a lockstep run has a few windows in flight at a time.
constexpr int kAllocatedSamples = 16;
constexpr auto kHistoryMemoryPolicy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;

template <class EntityQos>
void ApplyEndpointQos(EntityQos& qos, const EndpointQos& endpoint, bool data_sharing) {
  qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = endpoint.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                   : fdds::VOLATILE_DURABILITY_QOS;
  if (endpoint.keep_last_depth > 0) {
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = endpoint.keep_last_depth;
  } else {
    // KEEP_ALL: a sample leaves the history once every reader has acknowledged it, so the
    // limit is only reached if a reader stops acknowledging (then write() times out).
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    qos.resource_limits().max_samples = 8192;
    qos.resource_limits().max_samples_per_instance = 8192;
    qos.resource_limits().allocated_samples = kAllocatedSamples;
  }
  // Payloads as large as each sample is, allocated when first needed and reused after: the
  // bounded waveform types are up to 1001 points (80-310 KB serialised), while a window of
  // 100 steps needs 8-10 KB. Fast DDS's default (PREALLOCATED) reserved the maximum size for
  // every allocated sample of every writer and reader: 256 x 80 KB = 20 MB per endpoint, some
  // 30 MiB of each participant's 55 MiB resident (issue 19 item 9).
  qos.endpoint().history_memory_policy = kHistoryMemoryPolicy;
  if (!data_sharing) qos.data_sharing().off();
}

}  // namespace

fdds::DataWriterQos Domain::WriterQos(const EndpointQos& endpoint) const {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  ApplyEndpointQos(qos, endpoint, transport_ == DdsTransport::kDefault && !secure_);
  qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(1, 0);
  // A lost sample is repaired at the next heartbeat: 3 s by default would stall the lockstep.
  qos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100'000'000);
  return qos;
}

fdds::DataReaderQos Domain::ReaderQos(const EndpointQos& endpoint) const {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  ApplyEndpointQos(qos, endpoint, transport_ == DdsTransport::kDefault && !secure_);
  return qos;
}

ParticipantId Domain::participant_id() const {
  const auto& prefix = participant_->guid().guidPrefix;
  ParticipantId id{};
  std::copy(std::begin(prefix.value), std::end(prefix.value), id.begin());
  return id;
}

std::string Domain::RefusalHint() const {
  if (!secure_) return "";
  return fmt::format(
      " (DDS Security: the permissions do not let identity {} use this topic; each role may "
      "publish only its own topics, see security/security.h)",
      identity_);
}

std::string Domain::LocalHostName() {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) return "unknown-host";
  return host.data();
}

std::vector<std::string> Domain::RemoteAddresses(const std::string& host, std::int64_t pid) const {
  std::lock_guard lock(addresses_mutex_);
  const auto it = remote_addresses_.find(ProcessKey(host, pid));
  return it == remote_addresses_.end() ? std::vector<std::string>{} : it->second;
}

void Domain::DiscoveryListener::on_participant_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  if (info.status != Status::DISCOVERED_PARTICIPANT &&
      info.status != Status::CHANGED_QOS_PARTICIPANT) {
    return;
  }
  const std::vector<eprosima::fastrtps::rtps::octet>& data = info.info.m_userData.data_vec();
  const std::string text(data.begin(), data.end());
  const std::string host_tag = "kneecosim host=", pid_tag = " pid=";
  const std::size_t pid_at = text.rfind(pid_tag);
  if (text.rfind(host_tag, 0) != 0 || pid_at == std::string::npos) return;
  const std::string host = text.substr(host_tag.size(), pid_at - host_tag.size());
  std::int64_t pid = 0;
  try {
    pid = std::stoll(text.substr(pid_at + pid_tag.size()));
  } catch (const std::exception&) {
    return;  // not ours: never throw into Fast DDS
  }
  std::vector<std::string> addresses;
  for (const eprosima::fastrtps::rtps::Locator_t& locator : info.info.default_locators.unicast) {
    if (locator.kind != LOCATOR_KIND_UDPv4) continue;
    const std::string ip = eprosima::fastrtps::rtps::IPLocator::toIPv4string(locator);
    if (std::find(addresses.begin(), addresses.end(), ip) == addresses.end()) {
      addresses.push_back(ip);
    }
  }
  std::lock_guard lock(domain_.addresses_mutex_);
  domain_.remote_addresses_[ProcessKey(host, pid)] = std::move(addresses);
}

void SetRunId(WireRunId& wire, const std::string& run_id) {
  wire.fill('\0');
  std::memcpy(wire.data(), run_id.data(), std::min(run_id.size(), wire.size() - 1));
}

std::string GetRunId(const WireRunId& wire) {
  return std::string(wire.data(), strnlen(wire.data(), wire.size()));
}

RoleId ToWire(Role role) {
  switch (role) {
    case Role::kLeftLeg:
      return ROLE_LEFT_LEG;
    case Role::kRightLeg:
      return ROLE_RIGHT_LEG;
    case Role::kCrank:
      return ROLE_CRANK;
  }
  return ROLE_CRANK;
}

Role FromWire(RoleId role) {
  switch (role) {
    case ROLE_LEFT_LEG:
      return Role::kLeftLeg;
    case ROLE_RIGHT_LEG:
      return Role::kRightLeg;
    case ROLE_CRANK:
      return Role::kCrank;
  }
  throw ProtocolError(
      fmt::format("unknown role {} on the wire; valid: 0 (left_leg), "
                  "1 (right_leg), 2 (crank)",
                  static_cast<int>(role)));
}

namespace {

void ToPoint(const LegState& state, LegPoint& point) {
  point.step(state.step);
  point.q_rad(state.q_rad);
  point.qdot_rad_s(state.qdot_rad_s);
  point.qddot_rad_s2(state.qddot_rad_s2);
  point.drive_torque(state.drive_torque);
  point.kink_torque(state.kink_torque);
  point.kink_torque_rate(state.kink_torque_rate);
}

void ToPoint(const CrankState& state, CrankPoint& point) {
  point.step(state.step);
  point.theta_rad(state.theta_rad);
  point.omega_rad_s(state.omega_rad_s);
  point.alpha_rad_s2(state.alpha_rad_s2);
  point.q_ref_rad({state.q_ref_rad[0], state.q_ref_rad[1]});
  point.q_ref_rate_rad_s({state.q_ref_rate_rad_s[0], state.q_ref_rate_rad_s[1]});
}

LegState FromPoint(Role role, const LegPoint& point) {
  return LegState{role,
                  point.step(),
                  point.q_rad(),
                  point.qdot_rad_s(),
                  point.qddot_rad_s2(),
                  point.drive_torque(),
                  point.kink_torque(),
                  point.kink_torque_rate()};
}

CrankState FromPoint(const CrankPoint& point) {
  return CrankState{point.step(),
                    point.theta_rad(),
                    point.omega_rad_s(),
                    point.alpha_rad_s2(),
                    {point.q_ref_rad()[0], point.q_ref_rad()[1]},
                    {point.q_ref_rate_rad_s()[0], point.q_ref_rate_rad_s()[1]}};
}

}  // namespace

void ToWire(const RestartPoint& restart, const std::string& run_id, std::int32_t epoch,
            const std::array<WriterId, 3>& roster, RollbackMsg& message) {
  SetRunId(message.run_id(), run_id);
  message.epoch(epoch);
  message.window(restart.window);
  message.step(restart.step);
  for (const Role role : kAllRoles) {
    const WriterId& writer = roster[static_cast<std::size_t>(role)];
    std::copy(writer.begin(), writer.end(),
              message.roster().begin() + static_cast<std::size_t>(role) * writer.size());
  }
  message.left_leg().clear();
  message.right_leg().clear();
  message.crank().clear();
  for (const Sample& sample : restart.samples) {
    if (const auto* leg = std::get_if<LegState>(&sample)) {
      auto& points = leg->role == Role::kLeftLeg ? message.left_leg() : message.right_leg();
      points.emplace_back();
      ToPoint(*leg, points.back());
    } else {
      message.crank().emplace_back();
      ToPoint(std::get<CrankState>(sample), message.crank().back());
    }
  }
}

RestartPoint FromWire(const RollbackMsg& message) {
  RestartPoint restart{message.window(), message.step(), {}};
  for (const LegPoint& point : message.left_leg()) {
    restart.samples.emplace_back(FromPoint(Role::kLeftLeg, point));
  }
  for (const LegPoint& point : message.right_leg()) {
    restart.samples.emplace_back(FromPoint(Role::kRightLeg, point));
  }
  for (const CrankPoint& point : message.crank()) restart.samples.emplace_back(FromPoint(point));
  return restart;
}

std::array<WriterId, 3> RosterFromWire(const std::array<std::uint8_t, 36>& wire) {
  std::array<WriterId, 3> roster{};
  for (const Role r : kAllRoles) {
    auto& writer = roster[static_cast<std::size_t>(r)];
    const auto first = wire.begin() + static_cast<std::size_t>(r) * writer.size();
    std::copy(first, first + writer.size(), writer.begin());
  }
  return roster;
}

void ToWire(const Waveform& waveform, const std::string& run_id, std::int32_t epoch,
            LegWaveformMsg& message) {
  SetRunId(message.run_id(), run_id);
  message.epoch(epoch);
  message.window(waveform.window);
  message.iteration(waveform.iteration);
  message.role(ToWire(waveform.role));
  message.residual(waveform.residual);
  auto& points = message.points();
  points.resize(waveform.points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    ToPoint(std::get<LegState>(waveform.points[i]), points[i]);
  }
}

void ToWire(const Waveform& waveform, const std::string& run_id, std::int32_t epoch,
            CrankWaveformMsg& message) {
  SetRunId(message.run_id(), run_id);
  message.epoch(epoch);
  message.window(waveform.window);
  message.iteration(waveform.iteration);
  message.residual(waveform.residual);
  auto& points = message.points();
  points.resize(waveform.points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    ToPoint(std::get<CrankState>(waveform.points[i]), points[i]);
  }
}

Waveform FromWire(const LegWaveformMsg& message) {
  Waveform waveform{
      FromWire(message.role()), message.window(), message.iteration(), message.residual(), {}};
  waveform.points.reserve(message.points().size());
  for (const LegPoint& point : message.points()) {
    waveform.points.emplace_back(FromPoint(waveform.role, point));
  }
  return waveform;
}

Waveform FromWire(const CrankWaveformMsg& message) {
  Waveform waveform{Role::kCrank, message.window(), message.iteration(), message.residual(), {}};
  waveform.points.reserve(message.points().size());
  for (const CrankPoint& point : message.points()) waveform.points.emplace_back(FromPoint(point));
  return waveform;
}

}  // namespace kneecosim::dds_internal
