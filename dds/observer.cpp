// The passive observer (dds/observer.h): one reader for every table topic, the wire types
// decoded into named fields, and what discovery reports.

#include "dds/observer.h"

#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fmt/format.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantFactoryQos.hpp>
#include <mutex>
#include <sstream>

#include "dds/bus.h"
#include "model/errors.h"

namespace kneecosim::observe {

using namespace dds_internal;
namespace rtps = eprosima::fastrtps::rtps;

std::string Field::Text() const {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>) {
          return v;
        } else if constexpr (std::is_same_v<T, double>) {
          return fmt::format("{:.17g}", v);
        } else if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else {
          return std::to_string(v);
        }
      },
      value);
}

namespace {

const Field* FieldOf(const Row& row, const char* name) {
  for (const Field& field : row) {
    if (std::string_view(field.name) == name) return &field;
  }
  return nullptr;
}

}  // namespace

double NumberOf(const Row& row, const char* name, double fallback) {
  const Field* field = FieldOf(row, name);
  if (field == nullptr) return fallback;
  if (const auto* d = std::get_if<double>(&field->value)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&field->value)) return static_cast<double>(*i);
  return fallback;
}

std::string TextOf(const Row& row, const char* name) {
  const Field* field = FieldOf(row, name);
  return field == nullptr ? std::string() : field->Text();
}

bool BooleanOf(const Row& row, const char* name) {
  const Field* field = FieldOf(row, name);
  const auto* b = field == nullptr ? nullptr : std::get_if<bool>(&field->value);
  return b != nullptr && *b;
}

namespace {

Field TextField(const char* name, std::string value) { return {name, std::move(value)}; }
Field Number(const char* name, double value) { return {name, value}; }
Field Integer(const char* name, std::int64_t value) { return {name, value}; }
Field Boolean(const char* name, bool value) { return {name, value}; }

/// The role's name (RoleName), or "role<N>" for an enumerator this build does not know.
std::string RoleText(RoleId role) {
  try {
    return RoleName(FromWire(role));
  } catch (const ProtocolError&) {
    return fmt::format("role{}", static_cast<int>(role));
  }
}

// One Decode per wire type: the IDL fields in IDL order (the crank's arrays split by side).

Decoded Decode(const AnnounceMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            TextField("role", RoleText(m.role())), TextField("host", m.host().to_string()),
            Integer("pid", m.pid()), Integer("protocol_version", m.protocol_version()),
            TextField("build_id", m.build_id().to_string())}}};
}

Decoded Decode(const AnnounceAckMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            TextField("role", RoleText(m.role())), TextField("host", m.host().to_string()),
            Integer("pid", m.pid()), Boolean("accepted", m.accepted()), Integer("epoch", m.epoch()),
            TextField("reason", m.reason().to_string())}}};
}

Decoded Decode(const RunConfigMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          "",
          {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Integer("protocol_version", m.protocol_version()),
            TextField("build_id", m.build_id().to_string()), Integer("step_count", m.step_count()),
            TextField("scenario_json", m.scenario_json())}}};
}

Decoded Decode(const ReadyMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            TextField("role", RoleText(m.role())), TextField("host", m.host().to_string()),
            Integer("pid", m.pid())}}};
}

/// Participant `index` of a grant's roster as Fast DDS prints a GUID prefix ("01.0f.a3...").
std::string RosterEntry(const std::array<std::uint8_t, 36>& roster, std::size_t index) {
  std::vector<std::string> bytes;
  for (std::size_t i = 0; i < 12; ++i)
    bytes.push_back(fmt::format("{:02x}", roster[index * 12 + i]));
  return fmt::format("{}", fmt::join(bytes, "."));
}

Decoded Decode(const StepGrantMsg& m) {
  return {GetRunId(m.run_id()),
          m.granted_until_step(),
          "",
          {{TextField("run_id", GetRunId(m.run_id())),
            Integer("granted_until_step", m.granted_until_step()),
            TextField("roster_left_leg", RosterEntry(m.roster(), 0)),
            TextField("roster_right_leg", RosterEntry(m.roster(), 1)),
            TextField("roster_crank", RosterEntry(m.roster(), 2)), Integer("epoch", m.epoch())}}};
}

/// A rollback: one row; the samples it carries are counted, not listed.
Decoded Decode(const RollbackMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          "",
          {{TextField("run_id", GetRunId(m.run_id())), Integer("epoch", m.epoch()),
            Integer("window", m.window()), Integer("step", m.step()),
            TextField("roster_left_leg", RosterEntry(m.roster(), 0)),
            TextField("roster_right_leg", RosterEntry(m.roster(), 1)),
            TextField("roster_crank", RosterEntry(m.roster(), 2)),
            Integer("left_leg_samples", static_cast<std::int64_t>(m.left_leg().size())),
            Integer("right_leg_samples", static_cast<std::int64_t>(m.right_leg().size())),
            Integer("crank_samples", static_cast<std::int64_t>(m.crank().size()))}}};
}

Row LegRow(const std::string& run_id, std::int64_t window, std::int64_t iteration, double residual,
           std::int64_t epoch, const std::string& role, const LegPoint& p) {
  return {TextField("run_id", run_id),
          Integer("window", window),
          Integer("iteration", iteration),
          Number("residual", residual),
          Integer("epoch", epoch),
          Integer("step", p.step()),
          TextField("role", role),
          Number("q_rad", p.q_rad()),
          Number("qdot_rad_s", p.qdot_rad_s()),
          Number("qddot_rad_s2", p.qddot_rad_s2()),
          Number("drive_torque", p.drive_torque()),
          Number("kink_torque", p.kink_torque()),
          Number("kink_torque_rate", p.kink_torque_rate())};
}

Row CrankRow(const std::string& run_id, std::int64_t window, std::int64_t iteration,
             double residual, std::int64_t epoch, const CrankPoint& p) {
  return {TextField("run_id", run_id),
          Integer("window", window),
          Integer("iteration", iteration),
          Number("residual", residual),
          Integer("epoch", epoch),
          Integer("step", p.step()),
          Number("theta_rad", p.theta_rad()),
          Number("omega_rad_s", p.omega_rad_s()),
          Number("alpha_rad_s2", p.alpha_rad_s2()),
          Number("q_ref_left_rad", p.q_ref_rad()[0]),
          Number("q_ref_right_rad", p.q_ref_rad()[1]),
          Number("q_ref_rate_left_rad_s", p.q_ref_rate_rad_s()[0]),
          Number("q_ref_rate_right_rad_s", p.q_ref_rate_rad_s()[1])};
}

/// A waveform sample: one row per macro point; its step is the last point's.
Decoded Decode(const LegWaveformMsg& m) {
  Decoded decoded{GetRunId(m.run_id()), -1, RoleText(m.role()), {}};
  for (const LegPoint& p : m.points()) {
    decoded.rows.push_back(LegRow(decoded.run_id, m.window(), m.iteration(), m.residual(),
                                  m.epoch(), decoded.role, p));
    decoded.step = p.step();
  }
  return decoded;
}

Decoded Decode(const CrankWaveformMsg& m) {
  Decoded decoded{GetRunId(m.run_id()), -1, "crank", {}};
  for (const CrankPoint& p : m.points()) {
    decoded.rows.push_back(
        CrankRow(decoded.run_id, m.window(), m.iteration(), m.residual(), m.epoch(), p));
    decoded.step = p.step();
  }
  return decoded;
}

Decoded Decode(const StepDoneMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            TextField("role", RoleText(m.role())), Integer("foreign_samples", m.foreign_samples()),
            Integer("unknown_writer_samples", m.unknown_writer_samples()),
            Integer("epoch", m.epoch())}}};
}

Decoded Decode(const AbortMsg& m) {
  return {
      GetRunId(m.run_id()),
      m.step(),
      m.origin().to_string(),
      {{TextField("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
        TextField("origin", m.origin().to_string()), TextField("reason", m.reason().to_string())}}};
}

std::string PrefixText(const rtps::GuidPrefix_t& prefix) {
  std::ostringstream out;
  out << prefix;
  return out.str();
}
/// The participant of an endpoint's instance handle (its GUID: the prefix first).
std::string PrefixText(const rtps::InstanceHandle_t& handle) {
  rtps::GuidPrefix_t prefix;
  for (std::size_t i = 0; i < prefix.size; ++i) prefix.value[i] = handle.value[i];
  return PrefixText(prefix);
}

/// A DataReader of any table topic that decodes what it takes.
class AnyReader {
 public:
  virtual ~AnyReader() = default;
};

template <class PubSubType>
class PassiveReader final : public AnyReader, public fdds::DataReaderListener {
 public:
  PassiveReader(Domain& domain, const topics::Topic& topic, bool reliable, SampleHandler on_sample,
                MatchHandler on_match)
      : domain_(domain),
        topic_(topic),
        on_sample_(std::move(on_sample)),
        on_match_(std::move(on_match)),
        subscriber_(domain.SubscriberFor(topic)) {
    fdds::DataReaderQos qos = domain.ReaderQos(topic.qos);
    // Never data-sharing: a BEST_EFFORT data-sharing reader of a KEEP_ALL writer was seen to
    // fill the writer's history ("history full" at the crank, seconds after `hz` had exited);
    // over the shared-memory or UDP transport a best-effort reader costs the writer one send per
    // sample.
    qos.data_sharing().off();
    if (!reliable) {
      qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
      qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    }
    reader_ = subscriber_->create_datareader(domain_.GetTopic<PubSubType>(topic.name), qos, this);
    if (reader_ == nullptr) {
      throw ProtocolError(std::string("DDS: cannot create the observer's reader on ") + topic.name +
                          domain_.RefusalHint());
    }
  }
  ~PassiveReader() override { subscriber_->delete_datareader(reader_); }
  PassiveReader(const PassiveReader&) = delete;
  PassiveReader& operator=(const PassiveReader&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    typename PubSubType::type message;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      on_sample_(topic_, Decode(message),
                 PrefixText(info.sample_identity.writer_guid().guidPrefix));
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (on_match_ && status.current_count_change != 0) {
      on_match_(topic_, PrefixText(status.last_publication_handle), status.current_count_change);
    }
  }

 private:
  Domain& domain_;
  const topics::Topic& topic_;
  SampleHandler on_sample_;
  MatchHandler on_match_;
  fdds::Subscriber* subscriber_;  ///< every run's partition for a run-scoped topic
  fdds::DataReader* reader_ = nullptr;
};

template <class PubSubType>
std::unique_ptr<AnyReader> MakeReader(Domain& domain, const topics::Topic& topic, bool reliable,
                                      SampleHandler on_sample, MatchHandler on_match) {
  return std::make_unique<PassiveReader<PubSubType>>(domain, topic, reliable, std::move(on_sample),
                                                     std::move(on_match));
}

/// The reader of a table topic: its wire type.
std::unique_ptr<AnyReader> ReaderOf(Domain& domain, const topics::Topic& topic, bool reliable,
                                    SampleHandler on_sample, MatchHandler on_match) {
  using topics::TopicId;
  auto make = [&](auto* type) {
    using PubSubType = std::remove_pointer_t<decltype(type)>;
    if (PubSubType().getName() != std::string(topic.type)) {
      throw ProtocolError(fmt::format("the topic table says {} is of type {}, the IDL {}",
                                      topic.name, topic.type, PubSubType().getName()));
    }
    return MakeReader<PubSubType>(domain, topic, reliable, std::move(on_sample),
                                  std::move(on_match));
  };
  switch (topic.id) {
    case TopicId::kConfig:
      return make(static_cast<RunConfigMsgPubSubType*>(nullptr));
    case TopicId::kAnnounce:
      return make(static_cast<AnnounceMsgPubSubType*>(nullptr));
    case TopicId::kAnnounceAck:
      return make(static_cast<AnnounceAckMsgPubSubType*>(nullptr));
    case TopicId::kReady:
      return make(static_cast<ReadyMsgPubSubType*>(nullptr));
    case TopicId::kGrant:
      return make(static_cast<StepGrantMsgPubSubType*>(nullptr));
    case TopicId::kLeftLegState:
    case TopicId::kRightLegState:
      return make(static_cast<LegWaveformMsgPubSubType*>(nullptr));
    case TopicId::kCrankState:
      return make(static_cast<CrankWaveformMsgPubSubType*>(nullptr));
    case TopicId::kDone:
      return make(static_cast<StepDoneMsgPubSubType*>(nullptr));
    case TopicId::kAbort:
      return make(static_cast<AbortMsgPubSubType*>(nullptr));
    case TopicId::kRollback:
      return make(static_cast<RollbackMsgPubSubType*>(nullptr));
  }
  throw ProtocolError(fmt::format("no wire type for topic {}", topic.name));
}

// ---- Discovery

std::string DurabilityName(fdds::DurabilityQosPolicyKind kind) {
  switch (kind) {
    case fdds::VOLATILE_DURABILITY_QOS:
      return "VOLATILE";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "TRANSIENT_LOCAL";
    case fdds::TRANSIENT_DURABILITY_QOS:
      return "TRANSIENT";
    case fdds::PERSISTENT_DURABILITY_QOS:
      return "PERSISTENT";
  }
  return "?";
}

/// "key=value" words of a participant's user data (kneecosim's Domain writes "kneecosim
/// host=<host> pid=<pid>").
void ParseUserData(const std::vector<rtps::octet>& data, std::map<std::string, std::string>& out) {
  std::istringstream words(std::string(data.begin(), data.end()));
  std::string word;
  while (words >> word) {
    const auto equals = word.find('=');
    if (equals != std::string::npos && equals > 0) {
      out[word.substr(0, equals)] = word.substr(equals + 1);
    }
  }
}

/// Records what discovery reports, and hands every callback on to the listener Domain
/// installed (its own bookkeeping keeps working).
class DiscoveryRecorder final : public fdds::DomainParticipantListener {
 public:
  void Chain(fdds::DomainParticipantListener* previous) { previous_ = previous; }

  void on_participant_discovery(fdds::DomainParticipant* participant,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    {
      std::lock_guard lock(mutex_);
      const std::string prefix = PrefixText(info.info.m_guid.guidPrefix);
      switch (info.status) {
        case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
        case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT: {
          DiscoveredParticipant& entry = participants_[prefix];
          entry.name = info.info.m_participantName.to_string();
          ParseUserData(info.info.m_userData.data_vec(), entry.identity);
          for (const auto& property : info.info.m_properties) {
            const std::string key = property.first();
            if (key.rfind("kneecosim.", 0) == 0) entry.identity[key.substr(10)] = property.second();
          }
          break;
        }
        case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
        case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
          participants_.erase(prefix);
          std::erase_if(endpoints_, [&](const auto& e) { return e.second.participant == prefix; });
          break;
      }
    }
    if (previous_ != nullptr) previous_->on_participant_discovery(participant, std::move(info));
  }

  void on_subscriber_discovery(fdds::DomainParticipant* participant,
                               rtps::ReaderDiscoveryInfo&& info) override {
    Update(info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER, false, info.info);
    if (previous_ != nullptr) previous_->on_subscriber_discovery(participant, std::move(info));
  }

  void on_publisher_discovery(fdds::DomainParticipant* participant,
                              rtps::WriterDiscoveryInfo&& info) override {
    Update(info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER, true, info.info);
    if (previous_ != nullptr) previous_->on_publisher_discovery(participant, std::move(info));
  }

  std::map<std::string, DiscoveredParticipant> participants() const {
    std::lock_guard lock(mutex_);
    return participants_;
  }
  std::vector<DiscoveredEndpoint> endpoints() const {
    std::lock_guard lock(mutex_);
    std::vector<DiscoveredEndpoint> out;
    for (const auto& [guid, endpoint] : endpoints_) out.push_back(endpoint);
    return out;
  }

 private:
  /// A discovered reader's or writer's endpoint (ReaderProxyData or WriterProxyData: the
  /// fields read here are named alike), added or removed.
  template <class ProxyData>
  void Update(bool removed, bool writer, const ProxyData& data) {
    std::ostringstream key;
    key << data.guid();
    std::lock_guard lock(mutex_);
    if (removed) {
      endpoints_.erase(key.str());
      return;
    }
    endpoints_[key.str()] =
        DiscoveredEndpoint{writer,
                           PrefixText(data.guid().guidPrefix),
                           data.topicName().to_string(),
                           data.typeName().to_string(),
                           data.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS,
                           DurabilityName(data.m_qos.m_durability.kind)};
  }

  fdds::DomainParticipantListener* previous_ = nullptr;
  mutable std::mutex mutex_;
  std::map<std::string, DiscoveredParticipant> participants_;  ///< by GUID prefix
  std::map<std::string, DiscoveredEndpoint> endpoints_;        ///< by GUID
};

/// The observer's Domain, with `recorder` (if any) seeing every discovery event from the start:
/// the participant is created disabled, the recorder put in front of Domain's own listener, and
/// only then enabled.
std::unique_ptr<Domain> MakeObserverDomain(const DdsOptions& dds, DiscoveryRecorder* recorder) {
  if (recorder == nullptr) return std::make_unique<Domain>(dds, topics::kObserver);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantFactoryQos factory_qos;
  factory->get_qos(factory_qos);
  factory_qos.entity_factory().autoenable_created_entities = false;
  factory->set_qos(factory_qos);
  std::unique_ptr<Domain> domain;
  try {
    domain = std::make_unique<Domain>(dds, topics::kObserver);
  } catch (...) {
    factory_qos.entity_factory().autoenable_created_entities = true;
    factory->set_qos(factory_qos);
    throw;
  }
  factory_qos.entity_factory().autoenable_created_entities = true;
  factory->set_qos(factory_qos);
  fdds::DomainParticipant* participant =
      factory->lookup_participant(static_cast<fdds::DomainId_t>(dds.domain_id));
  if (participant == nullptr) throw ProtocolError("DDS: the observer participant vanished");
  recorder->Chain(const_cast<fdds::DomainParticipantListener*>(participant->get_listener()));
  if (participant->set_listener(recorder, fdds::StatusMask::none()) != ReturnCode_t::RETCODE_OK ||
      participant->enable() != ReturnCode_t::RETCODE_OK) {
    throw ProtocolError(fmt::format("DDS: cannot enable the observer on domain {}", dds.domain_id));
  }
  return domain;
}

/// The GUID prefix of this process's participant on `domain_id`.
std::string OwnPrefix(int domain_id) {
  fdds::DomainParticipant* participant =
      fdds::DomainParticipantFactory::get_instance()->lookup_participant(
          static_cast<fdds::DomainId_t>(domain_id));
  return participant == nullptr ? "" : PrefixText(participant->guid().guidPrefix);
}

}  // namespace

struct Observer::Impl {
  DiscoveryRecorder recorder;
  std::unique_ptr<Domain> domain;
  std::string own_prefix;
  std::mutex readers_mutex;
  std::vector<std::unique_ptr<AnyReader>> readers;
};

Observer::Observer(const DdsOptions& dds, bool discovery) : impl_(std::make_unique<Impl>()) {
  impl_->domain = MakeObserverDomain(dds, discovery ? &impl_->recorder : nullptr);
  impl_->own_prefix = OwnPrefix(dds.domain_id);
}

Observer::~Observer() { StopReading(); }

void Observer::Read(const topics::Topic& topic, bool reliable, SampleHandler on_sample,
                    MatchHandler on_match) {
  impl_->domain->CheckAllowed(topic, false);
  auto reader =
      ReaderOf(*impl_->domain, topic, reliable, std::move(on_sample), std::move(on_match));
  std::lock_guard lock(impl_->readers_mutex);
  impl_->readers.push_back(std::move(reader));
}

void Observer::StopReading() {
  std::vector<std::unique_ptr<AnyReader>> readers;
  {
    std::lock_guard lock(impl_->readers_mutex);
    readers.swap(impl_->readers);
  }
  readers.clear();
}

std::map<std::string, DiscoveredParticipant> Observer::Participants() const {
  std::map<std::string, DiscoveredParticipant> participants = impl_->recorder.participants();
  participants.erase(impl_->own_prefix);
  return participants;
}

std::vector<DiscoveredEndpoint> Observer::Endpoints() const {
  std::vector<DiscoveredEndpoint> endpoints = impl_->recorder.endpoints();
  std::erase_if(endpoints,
                [&](const DiscoveredEndpoint& e) { return e.participant == impl_->own_prefix; });
  return endpoints;
}

std::vector<std::string> Observer::RemoteAddresses(const std::string& host,
                                                   std::int64_t pid) const {
  return impl_->domain->RemoteAddresses(host, pid);
}

}  // namespace kneecosim::observe
