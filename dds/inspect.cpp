// `kneecosim topics | echo | hz | record`: a passive DDS participant that watches a run
// (dds/inspect.h, README.md, "Watching a run").

#include "dds/inspect.h"

#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantFactoryQos.hpp>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "dds/bus.h"
#include "dds/signal_watcher.h"
#include "model/errors.h"

namespace kneecosim::inspect {

using namespace dds_internal;
using Clock = std::chrono::steady_clock;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

/// The name every inspection participant has on the domain (shown by `topics` as a passive
/// observer, never as a co-simulation participant).
constexpr const char* kObserverName = "kneecosim-observer";
/// How often a waiting command looks at its stop conditions (SIGINT, count, timeout): every
/// wait is a condition-variable wait bounded by this.
constexpr std::chrono::milliseconds kPollPeriod{100};

// ---- Decoded samples: named fields, formatted once, printed as text, JSON or CSV.

/// One field of a decoded sample. Numbers are "%.17g" (round-trip exact).
struct Field {
  std::string name;
  std::string value;
  bool quoted = false;  ///< a string (JSON-quoted), not a number or boolean
};
using Row = std::vector<Field>;

/// A decoded sample: its run id, step and role (for filtering and for `record`'s stop rule), and
/// its rows (one, or one per step of a record batch).
struct Decoded {
  std::string run_id;
  std::int64_t step = 0;
  std::string role;  ///< "" if the type has none; the origin for an abort
  std::vector<Row> rows;
};

Field Text(const std::string& name, std::string value) { return {name, std::move(value), true}; }
Field Number(const std::string& name, double value) {
  return {name, fmt::format("{:.17g}", value), false};
}
Field Integer(const std::string& name, std::int64_t value) {
  return {name, std::to_string(value), false};
}
Field Boolean(const std::string& name, bool value) { return {name, value ? "true" : "false"}; }

std::string RoleText(RoleId role) {
  switch (role) {
    case ROLE_LEFT_LEG:
      return "left_leg";
    case ROLE_RIGHT_LEG:
      return "right_leg";
    case ROLE_CRANK:
      return "crank";
  }
  return fmt::format("role{}", static_cast<int>(role));
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string CsvValue(const Field& field) {
  if (field.value.find_first_of(",\"\n\r") == std::string::npos) return field.value;
  std::string out = "\"";
  for (const char c : field.value) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string FormatText(const Row& row) {
  std::string line;
  for (const Field& field : row) {
    if (!line.empty()) line += ' ';
    const bool plain = !field.quoted || (!field.value.empty() &&
                                         field.value.find_first_of(" \"\n") == std::string::npos);
    line += field.name + "=" + (plain ? field.value : JsonString(field.value));
  }
  return line;
}

std::string FormatJson(const Row& row) {
  std::string line = "{";
  for (const Field& field : row) {
    if (line.size() > 1) line += ',';
    line += JsonString(field.name) + ":" + (field.quoted ? JsonString(field.value) : field.value);
  }
  return line + "}";
}

std::string FormatCsvHeader(const Row& row) {
  std::string line;
  for (const Field& field : row) line += (line.empty() ? "" : ",") + field.name;
  return line;
}

std::string FormatCsv(const Row& row) {
  std::string line;
  for (std::size_t i = 0; i < row.size(); ++i) line += (i == 0 ? "" : ",") + CsvValue(row[i]);
  return line;
}

// One Decode per wire type: the IDL fields in IDL order (the crank's arrays split by side).

Decoded Decode(const AnnounceMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Text("role", RoleText(m.role())), Text("host", m.host().to_string()),
            Integer("pid", m.pid()), Integer("protocol_version", m.protocol_version()),
            Text("build_id", m.build_id().to_string())}}};
}

Decoded Decode(const AnnounceAckMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Text("role", RoleText(m.role())), Text("host", m.host().to_string()),
            Integer("pid", m.pid()), Boolean("accepted", m.accepted()), Integer("epoch", m.epoch()),
            Text("reason", m.reason().to_string())}}};
}

Decoded Decode(const RunConfigMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          "",
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Integer("protocol_version", m.protocol_version()),
            Text("build_id", m.build_id().to_string()), Integer("step_count", m.step_count()),
            Text("scenario_json", m.scenario_json())}}};
}

Decoded Decode(const ReadyMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          RoleText(m.role()),
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Text("role", RoleText(m.role())), Text("host", m.host().to_string()),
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
  return {
      GetRunId(m.run_id()),
      m.granted_until_step(),
      "",
      {{Text("run_id", GetRunId(m.run_id())), Integer("granted_until_step", m.granted_until_step()),
        Text("roster_left_leg", RosterEntry(m.roster(), 0)),
        Text("roster_right_leg", RosterEntry(m.roster(), 1)),
        Text("roster_crank", RosterEntry(m.roster(), 2)), Integer("epoch", m.epoch())}}};
}

/// A rollback: one row; the samples it carries are counted, not listed.
Decoded Decode(const RollbackMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          "",
          {{Text("run_id", GetRunId(m.run_id())), Integer("epoch", m.epoch()),
            Integer("window", m.window()), Integer("step", m.step()),
            Text("roster_left_leg", RosterEntry(m.roster(), 0)),
            Text("roster_right_leg", RosterEntry(m.roster(), 1)),
            Text("roster_crank", RosterEntry(m.roster(), 2)),
            Integer("left_leg_samples", static_cast<std::int64_t>(m.left_leg().size())),
            Integer("right_leg_samples", static_cast<std::int64_t>(m.right_leg().size())),
            Integer("crank_samples", static_cast<std::int64_t>(m.crank().size()))}}};
}

Row LegRow(const std::string& run_id, std::int64_t window, std::int64_t iteration, double residual,
           std::int64_t epoch, const std::string& role, const LegPoint& p) {
  return {Text("run_id", run_id),
          Integer("window", window),
          Integer("iteration", iteration),
          Number("residual", residual),
          Integer("epoch", epoch),
          Integer("step", p.step()),
          Text("role", role),
          Number("q_rad", p.q_rad()),
          Number("qdot_rad_s", p.qdot_rad_s()),
          Number("qddot_rad_s2", p.qddot_rad_s2()),
          Number("drive_torque", p.drive_torque()),
          Number("kink_torque", p.kink_torque()),
          Number("kink_torque_rate", p.kink_torque_rate())};
}

Row CrankRow(const std::string& run_id, std::int64_t window, std::int64_t iteration,
             double residual, std::int64_t epoch, const CrankPoint& p) {
  return {Text("run_id", run_id),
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
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Text("role", RoleText(m.role())), Integer("foreign_samples", m.foreign_samples()),
            Integer("unknown_writer_samples", m.unknown_writer_samples()),
            Integer("epoch", m.epoch())}}};
}

Decoded Decode(const AbortMsg& m) {
  return {GetRunId(m.run_id()),
          m.step(),
          m.origin().to_string(),
          {{Text("run_id", GetRunId(m.run_id())), Integer("step", m.step()),
            Text("origin", m.origin().to_string()), Text("reason", m.reason().to_string())}}};
}

// ---- Passive readers of any project topic, behind one type-erased interface.

/// Receives each decoded sample (on a Fast DDS thread; must not block on DDS) with the GUID
/// prefix of the participant that wrote it.
using SampleHandler = std::function<void(Decoded&&, const std::string& writer_participant)>;

std::string PrefixText(const rtps::GuidPrefix_t& prefix) {
  std::ostringstream out;
  out << prefix;
  return out.str();
}

/// A DataReader that decodes what it takes.
class AnyReader {
 public:
  virtual ~AnyReader() = default;
};

template <class PubSubType>
class PassiveReader final : public AnyReader, public fdds::DataReaderListener {
 public:
  PassiveReader(Domain& domain, const std::string& topic, const fdds::DataReaderQos& qos,
                SampleHandler on_sample)
      : domain_(domain), on_sample_(std::move(on_sample)) {
    reader_ =
        domain_.subscriber()->create_datareader(domain_.GetTopic<PubSubType>(topic), qos, this);
    if (reader_ == nullptr) throw ProtocolError("DDS: cannot create a reader on " + topic);
  }
  ~PassiveReader() override { domain_.subscriber()->delete_datareader(reader_); }
  PassiveReader(const PassiveReader&) = delete;
  PassiveReader& operator=(const PassiveReader&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    typename PubSubType::type message;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      on_sample_(Decode(message), PrefixText(info.sample_identity.writer_guid().guidPrefix));
    }
  }

 private:
  Domain& domain_;
  SampleHandler on_sample_;
  fdds::DataReader* reader_ = nullptr;
};

/// One row of the topic table: everything the tools know about a project topic.
struct TopicSpec {
  const char* name;
  EndpointQos qos;  ///< the project's QoS for it (durability, history)
  bool per_step;    ///< state and record topics: read BEST_EFFORT by echo and hz
  std::string (*type_name)();
  std::unique_ptr<AnyReader> (*make_reader)(Domain&, const std::string&, const fdds::DataReaderQos&,
                                            SampleHandler);
};

template <class PubSubType>
std::string TypeNameOf() {
  PubSubType type;
  return type.getName();
}

template <class PubSubType>
std::unique_ptr<AnyReader> MakeReader(Domain& domain, const std::string& topic,
                                      const fdds::DataReaderQos& qos, SampleHandler on_sample) {
  return std::make_unique<PassiveReader<PubSubType>>(domain, topic, qos, std::move(on_sample));
}

template <class PubSubType>
constexpr TopicSpec Spec(const char* name, EndpointQos qos, bool per_step) {
  return {name, qos, per_step, &TypeNameOf<PubSubType>, &MakeReader<PubSubType>};
}

/// The one topic -> type table (README.md, "Over DDS").
const std::array<TopicSpec, 11> kTopicTable = {{
    Spec<RunConfigMsgPubSubType>(kConfigTopic, kConfigQos, false),
    Spec<AnnounceMsgPubSubType>(kAnnounceTopic, kHandshakeQos, false),
    Spec<AnnounceAckMsgPubSubType>(kAnnounceAckTopic, kHandshakeQos, false),
    Spec<ReadyMsgPubSubType>(kReadyTopic, kHandshakeQos, false),
    Spec<StepGrantMsgPubSubType>(kGrantTopic, kGrantQos, false),
    Spec<LegWaveformMsgPubSubType>(kLeftLegStateTopic, kStateQos, true),
    Spec<LegWaveformMsgPubSubType>(kRightLegStateTopic, kStateQos, true),
    Spec<CrankWaveformMsgPubSubType>(kCrankStateTopic, kStateQos, true),
    Spec<StepDoneMsgPubSubType>(kDoneTopic, kDoneQos, false),
    Spec<AbortMsgPubSubType>(kAbortTopic, kAbortQos, false),
    Spec<RollbackMsgPubSubType>(kRollbackTopic, kRollbackQos, false),
}};

const TopicSpec* FindTopic(const std::string& name) {
  for (const TopicSpec& spec : kTopicTable) {
    if (name == spec.name) return &spec;
  }
  return nullptr;
}

/// The waveform (state) topics: what `record` must see every sample of.
bool IsRecordTopic(const TopicSpec& spec) {
  return spec.name == std::string(kLeftLegStateTopic) ||
         spec.name == std::string(kRightLegStateTopic) ||
         spec.name == std::string(kCrankStateTopic);
}

/// The QoS of a passive reader: the project's durability and history, but BEST_EFFORT and
/// VOLATILE unless `reliable` (then the writer keeps each sample until this reader acknowledged
/// it: lossless, at a cost to the writer).
fdds::DataReaderQos PassiveQos(const Domain& domain, const TopicSpec& spec, bool reliable) {
  fdds::DataReaderQos qos = domain.ReaderQos(spec.qos);
  // Never data-sharing: a BEST_EFFORT data-sharing reader of a KEEP_ALL writer was seen to fill
  // the writer's history ("history full" at the crank, seconds after `hz` had exited); over the
  // shared-memory or UDP transport a best-effort reader costs the writer one send per sample.
  qos.data_sharing().off();
  if (!reliable) {
    qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  }
  return qos;
}

// ---- Discovery: what `topics` lists.

/// One remote DataWriter or DataReader.
struct Endpoint {
  bool writer = false;
  std::string participant;  ///< GUID prefix
  std::string topic, type_name;
  bool reliable = false;
  std::string durability;
};

/// One remote participant.
struct ParticipantEntry {
  std::string name;
  std::map<std::string, std::string> identity;  ///< host, pid, run_id, ... (user data, properties)
};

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
          ParticipantEntry& entry = participants_[prefix];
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
    const rtps::ReaderProxyData& data = info.info;
    Update(info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER, false, data.guid(),
           data.topicName().to_string(), data.typeName().to_string(),
           data.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS,
           DurabilityName(data.m_qos.m_durability.kind));
    if (previous_ != nullptr) previous_->on_subscriber_discovery(participant, std::move(info));
  }

  void on_publisher_discovery(fdds::DomainParticipant* participant,
                              rtps::WriterDiscoveryInfo&& info) override {
    const rtps::WriterProxyData& data = info.info;
    Update(info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER, true, data.guid(),
           data.topicName().to_string(), data.typeName().to_string(),
           data.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS,
           DurabilityName(data.m_qos.m_durability.kind));
    if (previous_ != nullptr) previous_->on_publisher_discovery(participant, std::move(info));
  }

  std::map<std::string, ParticipantEntry> participants() const {
    std::lock_guard lock(mutex_);
    return participants_;
  }
  std::vector<Endpoint> endpoints() const {
    std::lock_guard lock(mutex_);
    std::vector<Endpoint> out;
    for (const auto& [guid, endpoint] : endpoints_) out.push_back(endpoint);
    return out;
  }

 private:
  void Update(bool removed, bool writer, const rtps::GUID_t& guid, std::string topic,
              std::string type_name, bool reliable, std::string durability) {
    std::ostringstream key;
    key << guid;
    std::lock_guard lock(mutex_);
    if (removed) {
      endpoints_.erase(key.str());
      return;
    }
    endpoints_[key.str()] =
        Endpoint{writer,   PrefixText(guid.guidPrefix), std::move(topic), std::move(type_name),
                 reliable, std::move(durability)};
  }

  fdds::DomainParticipantListener* previous_ = nullptr;
  mutable std::mutex mutex_;
  std::map<std::string, ParticipantEntry> participants_;  ///< by GUID prefix
  std::map<std::string, Endpoint> endpoints_;             ///< by GUID
};

/// The observer's Domain, with `recorder` (if any) seeing every discovery event from the start:
/// the participant is created disabled, the recorder put in front of Domain's own listener, and
/// only then enabled.
std::unique_ptr<Domain> MakeObserverDomain(const DdsOptions& dds, DiscoveryRecorder* recorder) {
  if (recorder == nullptr) return std::make_unique<Domain>(dds, kObserverName);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantFactoryQos factory_qos;
  factory->get_qos(factory_qos);
  factory_qos.entity_factory().autoenable_created_entities = false;
  factory->set_qos(factory_qos);
  std::unique_ptr<Domain> domain;
  try {
    domain = std::make_unique<Domain>(dds, kObserverName);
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

/// SIGINT / SIGTERM -> a flag and a wake-up of whoever waits on `changed`.
struct StopSignal {
  StopSignal(std::mutex& mutex, std::condition_variable& changed) {
    watcher.SetHandler([&mutex, &changed, this](int) {
      std::lock_guard lock(mutex);
      stopped = true;
      changed.notify_all();
    });
  }
  bool stopped = false;  ///< guarded by the mutex given
  SignalWatcher watcher;
};

/// Prints one line to stdout at once (a pipe sees every sample as it arrives).
void PrintLine(const std::string& line) {
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

std::string Describe(const DdsOptions& dds) {
  return fmt::format("domain {}, --dds-transport {}", dds.domain_id,
                     DdsTransportName(dds.transport));
}

std::string TopicFileStem(const std::string& topic) {
  std::string stem = topic;
  std::replace(stem.begin(), stem.end(), '/', '_');
  return stem;
}

}  // namespace

std::vector<std::string> ProjectTopicNames() {
  std::vector<std::string> names;
  for (const TopicSpec& spec : kTopicTable) names.emplace_back(spec.name);
  return names;
}

void ValidateTopic(const std::string& topic) {
  if (FindTopic(topic) != nullptr) return;
  std::string valid;
  for (const TopicSpec& spec : kTopicTable)
    valid += (valid.empty() ? "" : ", ") + std::string(spec.name);
  throw ConfigError(fmt::format("topic '{}': not a kneecosim topic; valid: {}", topic, valid));
}

EchoFormat ParseEchoFormat(const std::string& name) {
  if (name == "text") return EchoFormat::kText;
  if (name == "json") return EchoFormat::kJson;
  if (name == "csv") return EchoFormat::kCsv;
  throw ConfigError(fmt::format("--format {}: unknown format; valid: text, json, csv", name));
}

RecordFormat ParseRecordFormat(const std::string& name) {
  if (name == "csv") return RecordFormat::kCsv;
  if (name == "jsonl") return RecordFormat::kJsonl;
  throw ConfigError(fmt::format("--format {}: unknown format; valid: csv, jsonl", name));
}

// ---- topics

int RunTopics(const DdsOptions& dds, double discovery_s) {
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  DiscoveryRecorder recorder;
  // Run ids come from participants' properties or user data when they carry one, else from the
  // samples they write (every sample carries its run id): passive readers on every project
  // topic attribute each sample's run id to its writer's participant.
  std::map<std::string, std::set<std::string>> run_ids;  // by GUID prefix
  const std::unique_ptr<Domain> domain = MakeObserverDomain(dds, &recorder);
  std::vector<std::unique_ptr<AnyReader>> readers;
  for (const TopicSpec& spec : kTopicTable) {
    readers.push_back(spec.make_reader(*domain, spec.name,
                                       PassiveQos(*domain, spec, !spec.per_step),
                                       [&](Decoded&& decoded, const std::string& writer) {
                                         if (decoded.run_id.empty()) return;
                                         std::lock_guard lock(mutex);
                                         run_ids[writer].insert(decoded.run_id);
                                       }));
  }
  const std::string self = OwnPrefix(dds.domain_id);
  fmt::print(stderr, "topics: listening to discovery for {} s ({})\n", discovery_s, Describe(dds));
  {
    std::unique_lock lock(mutex);
    changed.wait_for(lock, std::chrono::duration<double>(discovery_s),
                     [&] { return stop.stopped; });
  }
  const auto participants = recorder.participants();
  const auto endpoints = recorder.endpoints();
  std::map<std::string, std::set<std::string>> seen_run_ids;
  {
    std::lock_guard lock(mutex);
    seen_run_ids = run_ids;
  }

  struct ParticipantLine {
    std::string role, host, pid, run_id, name;
  };
  std::vector<ParticipantLine> lines;
  for (const auto& [prefix, entry] : participants) {
    if (prefix == self) continue;
    ParticipantLine line;
    line.name = entry.name;
    if (entry.name == kObserverName) {
      line.role = "observer (passive)";
    } else if (entry.name.rfind("kneecosim-", 0) == 0) {
      line.role = entry.name.substr(10);
    } else {
      line.role = "foreign";
    }
    const auto get = [&](const char* key) {
      const auto it = entry.identity.find(key);
      return it == entry.identity.end() ? std::string("-") : it->second;
    };
    line.host = get("host");
    line.pid = get("pid");
    line.run_id = get("run_id");
    if (line.run_id == "-") {
      const auto it = seen_run_ids.find(prefix);
      if (it != seen_run_ids.end()) line.run_id = fmt::format("{}", fmt::join(it->second, " "));
    }
    lines.push_back(line);
  }
  std::sort(lines.begin(), lines.end(), [](const auto& a, const auto& b) {
    return std::tie(a.role, a.host, a.pid) < std::tie(b.role, b.host, b.pid);
  });
  fmt::print("participants on domain {} ({}):\n", dds.domain_id, lines.size());
  fmt::print("  {:<20} {:<16} {:>8}  {}\n", "role", "host", "pid", "run id");
  for (const ParticipantLine& line : lines) {
    fmt::print("  {:<20} {:<16} {:>8}  {}\n", line.role, line.host, line.pid, line.run_id);
  }

  struct TopicLine {
    std::set<std::string> types;
    int writers = 0, readers = 0;
    std::set<std::string> reliability, durability;
  };
  std::map<std::string, TopicLine> topics;
  for (const Endpoint& endpoint : endpoints) {
    if (endpoint.participant == self) continue;
    TopicLine& line = topics[endpoint.topic];
    line.types.insert(endpoint.type_name);
    (endpoint.writer ? line.writers : line.readers) += 1;
    line.reliability.insert(std::string(endpoint.writer ? "w:" : "r:") +
                            (endpoint.reliable ? "RELIABLE" : "BEST_EFFORT"));
    line.durability.insert(std::string(endpoint.writer ? "w:" : "r:") + endpoint.durability);
  }
  fmt::print("topics on domain {} ({}):\n", dds.domain_id, topics.size());
  fmt::print("  {:<28} {:<26} {:>3} {:>3}  {:<28} {}\n", "topic", "type", "w", "r", "reliability",
             "durability");
  for (const auto& [name, line] : topics) {
    const TopicSpec* spec = FindTopic(name);
    std::string type = fmt::format("{}", fmt::join(line.types, "|"));
    std::string mark;
    if (spec == nullptr) {
      mark = "  (foreign)";
    } else if (line.types.size() != 1 || *line.types.begin() != spec->type_name()) {
      mark = fmt::format("  (type mismatch: kneecosim uses {})", spec->type_name());
    }
    fmt::print("  {:<28} {:<26} {:>3} {:>3}  {:<28} {}{}\n", name, type, line.writers, line.readers,
               fmt::format("{}", fmt::join(line.reliability, " ")),
               fmt::format("{}", fmt::join(line.durability, " ")), mark);
  }
  return 0;
}

// ---- echo

int RunEcho(const DdsOptions& dds, const EchoOptions& options) {
  ValidateTopic(options.topic);
  const TopicSpec& spec = *FindTopic(options.topic);
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::int64_t printed = 0, foreign = 0;
  bool header_printed = false;
  const std::unique_ptr<Domain> domain = MakeObserverDomain(dds, nullptr);
  const std::unique_ptr<AnyReader> reader =
      spec.make_reader(*domain, spec.name, PassiveQos(*domain, spec, !spec.per_step),
                       [&](Decoded&& decoded, const std::string&) {
                         std::lock_guard lock(mutex);
                         if (options.count > 0 && printed >= options.count) return;
                         if (!dds.run_id.empty() && decoded.run_id != dds.run_id) {
                           ++foreign;
                           return;
                         }
                         for (const Row& row : decoded.rows) {
                           switch (options.format) {
                             case EchoFormat::kText:
                               PrintLine(FormatText(row));
                               break;
                             case EchoFormat::kJson:
                               PrintLine(FormatJson(row));
                               break;
                             case EchoFormat::kCsv:
                               if (!header_printed) PrintLine(FormatCsvHeader(row));
                               header_printed = true;
                               PrintLine(FormatCsv(row));
                               break;
                           }
                         }
                         ++printed;
                         changed.notify_all();
                       });
  fmt::print(stderr, "echo: listening on {} ({}{})\n", options.topic, Describe(dds),
             dds.run_id.empty() ? "" : ", run " + dds.run_id);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.timeout_s));
  std::unique_lock lock(mutex);
  while (!stop.stopped && (options.count == 0 || printed < options.count)) {
    if (options.timeout_s > 0 && Clock::now() >= deadline) {
      fmt::print(stderr, "echo: timeout after {} s: {} of {} samples on {}\n", options.timeout_s,
                 printed, options.count, options.topic);
      return 1;
    }
    changed.wait_for(lock, kPollPeriod);
  }
  return 0;
}

// ---- hz

int RunHz(const DdsOptions& dds, const HzOptions& options) {
  ValidateTopic(options.topic);
  if (!(options.window_s > 0)) {
    throw ConfigError(fmt::format("--window {}: must be > 0 seconds", options.window_s));
  }
  const TopicSpec& spec = *FindTopic(options.topic);
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::deque<Clock::time_point> arrivals;
  std::int64_t total = 0;
  const auto window =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.window_s));
  const std::unique_ptr<Domain> domain = MakeObserverDomain(dds, nullptr);
  const std::unique_ptr<AnyReader> reader =
      spec.make_reader(*domain, spec.name, PassiveQos(*domain, spec, !spec.per_step),
                       [&](Decoded&& decoded, const std::string&) {
                         if (!dds.run_id.empty() && decoded.run_id != dds.run_id) return;
                         const auto now = Clock::now();
                         std::lock_guard lock(mutex);
                         arrivals.push_back(now);
                         ++total;
                       });
  fmt::print(stderr, "hz: listening on {} ({}), window {} s\n", options.topic, Describe(dds),
             options.window_s);
  std::unique_lock lock(mutex);
  auto next_print = Clock::now() + window;
  // --timeout: the --count windows (without --count: a first sample) must come by then.
  const auto deadline = options.timeout_s > 0
                            ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(options.timeout_s))
                            : Clock::time_point::max();
  std::int64_t windows = 0;
  while (!stop.stopped && (options.count == 0 || windows < options.count)) {
    const bool deadline_applies = options.count > 0 || total == 0;
    if (deadline_applies && Clock::now() >= deadline) {
      fmt::print(
          stderr, "hz: timeout after {} s: {} samples on {}{}\n", options.timeout_s, total,
          options.topic,
          options.count > 0 ? fmt::format(", {} of {} windows", windows, options.count) : "");
      return 1;
    }
    const auto wake = deadline_applies ? std::min(next_print, deadline) : next_print;
    if (!changed.wait_until(lock, wake, [&] { return stop.stopped; })) {
      const auto now = Clock::now();
      if (now < next_print) continue;  // the deadline, checked above
      next_print = now + window;
      if (total == 0) continue;  // windows count from the first sample (discovery takes time)
      ++windows;
      while (!arrivals.empty() && arrivals.front() < now - window) arrivals.pop_front();
      if (arrivals.size() < 2) {
        fmt::print("{}: no messages in the last {} s ({} in all)\n", options.topic,
                   options.window_s, total);
        std::fflush(stdout);
        continue;
      }
      double sum = 0, sum_sq = 0, min = INFINITY, max = 0;
      for (std::size_t i = 1; i < arrivals.size(); ++i) {
        const double dt = std::chrono::duration<double>(arrivals[i] - arrivals[i - 1]).count();
        sum += dt;
        sum_sq += dt * dt;
        min = std::min(min, dt);
        max = std::max(max, dt);
      }
      const double n = static_cast<double>(arrivals.size() - 1);
      const double mean = sum / n;
      const double std_dev = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
      fmt::print(
          "{}: rate {:.1f} Hz  interval min {:.3f} ms  max {:.3f} ms  mean {:.3f} ms  std {:.3f} "
          "ms  ({} samples in {} s)\n",
          options.topic, 1.0 / mean, min * 1e3, max * 1e3, mean * 1e3, std_dev * 1e3,
          arrivals.size(), options.window_s);
      std::fflush(stdout);
    }
  }
  return 0;
}

// ---- record

namespace {

/// One topic's output file, opened at its first row.
struct TopicFile {
  std::filesystem::path path;
  std::ofstream stream;
  std::int64_t samples = 0, rows = 0;
  std::int64_t first_step = 0, last_step = 0;
};

}  // namespace

int RunRecord(const DdsOptions& dds, const RecordOptions& options) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::exists(options.out, error)) {
    throw ConfigError(
        fmt::format("--out {}: already exists; record writes a new folder", options.out.string()));
  }
  if (!fs::create_directories(options.out, error)) {
    throw ConfigError(
        fmt::format("--out {}: cannot create it ({})", options.out.string(), error.message()));
  }
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::map<std::string, TopicFile> files;
  std::set<std::string> run_ids_seen;
  std::string run_id = dds.run_id;  // "" until the first sample picks the run
  std::int64_t foreign = 0;
  std::map<std::string, std::int64_t> done_step, recorded_step;  // by role
  std::optional<std::string> abort_reason;
  const char* extension = options.format == RecordFormat::kCsv ? ".csv" : ".jsonl";

  const auto on_sample = [&](const TopicSpec& spec, Decoded&& decoded) {
    std::lock_guard lock(mutex);
    if (!decoded.run_id.empty()) run_ids_seen.insert(decoded.run_id);
    if (run_id.empty() && !decoded.run_id.empty()) run_id = decoded.run_id;
    if (decoded.run_id != run_id) {
      ++foreign;
      return;
    }
    TopicFile& file = files[spec.name];
    if (!file.stream.is_open()) {
      file.path = options.out / (TopicFileStem(spec.name) + extension);
      file.stream.open(file.path);
      if (options.format == RecordFormat::kCsv && !decoded.rows.empty()) {
        file.stream << FormatCsvHeader(decoded.rows.front()) << '\n';
      }
    }
    if (file.samples == 0) file.first_step = decoded.step;
    ++file.samples;
    file.last_step = decoded.step;
    for (const Row& row : decoded.rows) {
      file.stream << (options.format == RecordFormat::kCsv ? FormatCsv(row) : FormatJson(row))
                  << '\n';
      ++file.rows;
    }
    if (IsRecordTopic(spec)) {
      recorded_step[decoded.role] = std::max(recorded_step[decoded.role], decoded.step);
    } else if (spec.name == std::string(kDoneTopic)) {
      done_step[decoded.role] = decoded.step;
    } else if (spec.name == std::string(kAbortTopic) && !abort_reason) {
      abort_reason =
          fmt::format("aborted by {}: {}", decoded.role, decoded.rows.front().back().value);
    }
    changed.notify_all();
  };

  const std::unique_ptr<Domain> domain = MakeObserverDomain(dds, nullptr);
  std::vector<std::unique_ptr<AnyReader>> readers;
  for (const TopicSpec& spec : kTopicTable) {
    const bool reliable = !spec.per_step || IsRecordTopic(spec) || options.reliable_state;
    readers.push_back(spec.make_reader(*domain, spec.name, PassiveQos(*domain, spec, reliable),
                                       [&on_sample, &spec](Decoded&& decoded, const std::string&) {
                                         on_sample(spec, std::move(decoded));
                                       }));
  }
  fmt::print(stderr, "record: listening ({}{}), writing {}\n", Describe(dds),
             dds.run_id.empty() ? "" : ", run " + dds.run_id, options.out.string());

  // Finished once every role's done is in and its record topic has reached that step (done and
  // the last batch travel on different topics: either may arrive first).
  const auto finished = [&] {
    if (done_step.size() < kAllRoles.size()) return false;
    for (const auto& [role, step] : done_step) {
      const auto it = recorded_step.find(role);
      if (it == recorded_step.end() || it->second < step) return false;
    }
    return true;
  };
  constexpr std::chrono::seconds kLastBatchGrace{5};
  const auto start = Clock::now();
  std::optional<Clock::time_point> all_done_at;
  std::string stopped_by;
  auto last_flush = Clock::now();
  {
    std::unique_lock lock(mutex);
    while (true) {
      if (stop.stopped) {
        stopped_by = "signal";
        break;
      }
      if (abort_reason) {
        stopped_by = "abort";
        break;
      }
      if (finished()) {
        stopped_by = "done";
        break;
      }
      if (done_step.size() == kAllRoles.size()) {
        if (!all_done_at) all_done_at = Clock::now();
        if (Clock::now() - *all_done_at > kLastBatchGrace) {
          stopped_by = "done (last record batch missing)";
          break;
        }
      }
      if (options.timeout_s > 0 &&
          Clock::now() - start > std::chrono::duration<double>(options.timeout_s)) {
        stopped_by = "timeout";
        break;
      }
      changed.wait_for(lock, kPollPeriod);
      if (Clock::now() - last_flush > std::chrono::milliseconds(500)) {
        for (auto& [name, file] : files) file.stream.flush();
        last_flush = Clock::now();
      }
    }
  }
  readers.clear();  // no callback writes after this
  std::lock_guard lock(mutex);
  if (files.empty()) {
    // No sample of any run came: the folder this command created stays empty, so it goes (no
    // half-made record to mistake for one).
    fs::remove(options.out, error);
    fmt::print(stderr, "record: no sample of {} came ({}); nothing written, {} not created\n",
               run_id.empty() ? std::string("any run") : "run " + run_id,
               stopped_by == "timeout" ? fmt::format("--timeout {} s", options.timeout_s)
                                       : "stopped by " + stopped_by,
               options.out.string());
    return stopped_by == "signal" ? 0 : 1;
  }
  std::string topics_json;
  for (auto& [name, file] : files) {
    file.stream.close();
    topics_json += fmt::format(
        "{}    {}: {{\"file\": {}, \"samples\": {}, \"rows\": {}, \"first_step\": {}, "
        "\"last_step\": {}}}",
        topics_json.empty() ? "" : ",\n", JsonString(name),
        JsonString(file.path.filename().string()), file.samples, file.rows, file.first_step,
        file.last_step);
  }
  std::string seen;
  for (const std::string& id : run_ids_seen) seen += (seen.empty() ? "" : ", ") + JsonString(id);
  std::ofstream summary(options.out / "record.json");
  summary << fmt::format(
      "{{\n  \"domain\": {},\n  \"dds_transport\": {},\n  \"run_id\": {},\n  \"run_ids_seen\": "
      "[{}],\n  \"foreign_samples_ignored\": {},\n  \"reliable_state\": {},\n  \"stopped_by\": "
      "{},\n{}  \"topics\": {{\n{}\n  }}\n}}\n",
      dds.domain_id, JsonString(DdsTransportName(dds.transport)), JsonString(run_id), seen, foreign,
      options.reliable_state ? "true" : "false", JsonString(stopped_by),
      abort_reason ? fmt::format("  \"abort\": {},\n", JsonString(*abort_reason)) : "",
      topics_json);
  fmt::print(stderr, "record: {} topics of run {} in {} (stopped by {})\n", files.size(),
             run_id.empty() ? "(none seen)" : run_id, options.out.string(), stopped_by);
  return stopped_by == "done" || stopped_by == "signal" ? 0 : 1;
}

}  // namespace kneecosim::inspect
