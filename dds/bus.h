#pragma once
/// @file
/// Internal to dds/: RAII wrappers around the Fast DDS entities kneecosim uses (each endpoint of
/// a table topic opened with the table's QoS and only by the processes the table gives it:
/// dds/topics.h), and the conversion between wire types and runtime/messages.h. This is the one
/// header outside generated code that includes fastdds/; nothing outside dds/ includes it.

#include <array>
#include <atomic>
#include <chrono>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>

#include "dds/dds_options.h"
#include "dds/round_trace.h"
#include "dds/topics.h"
#include "idl/kneecosimPubSubTypes.h"
#include "model/errors.h"
#include "runtime/messages.h"
#include "runtime/restart_point.h"
#include "runtime/scenario.h"

namespace kneecosim::dds_internal {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

using topics::EndpointQos;
using topics::ProcessSet;
using topics::TopicId;

/// The state topic a role writes: its waveforms (read by the other participants and the
/// orchestrator).
TopicId StateTopic(Role role);

/// Most points in one waveform sample (the bound of the IDL sequences): a window of
/// kMaxWindowSteps, or the left leg's history of tau / h + 1 samples.
inline constexpr std::size_t kMaxWaveformPoints = 1001;
static_assert(kMaxWaveformPoints >= static_cast<std::size_t>(kMaxWindowSteps));

/// A process whose DDS participant is silent for this long is lost (its endpoints unmatched; a
/// participant notices a lost orchestrator within 2 s: docs/design.md).
/// 750 ms: a kill -9 is noticed within about 0.8 s (docs/faults.md has the measured times);
/// announced every 150 ms, five chances per lease even on a loaded machine (any
/// message from the process renews the lease too, and a running participant sends one every step).
inline constexpr std::chrono::milliseconds kParticipantLease{750};
inline constexpr std::chrono::milliseconds kParticipantAnnouncement{150};

/// The GUID prefix of a DDS entity: the DomainParticipant (one per process) it belongs to. Fast
/// DDS's instance handle of a publication or subscription is the entity's GUID (prefix, then
/// entity id).
using ParticipantId = std::array<std::uint8_t, 12>;
/// The participant of a sample's writer.
using WriterId = ParticipantId;
inline ParticipantId ParticipantOf(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  ParticipantId id{};
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = handle.value[i];
  return id;
}

/// The participants of the endpoints matched with one of ours, kept from the match callbacks
/// (Fast DDS 2.9's get_matched_subscriptions is unsupported). A count alone cannot tell the peer
/// a run waits for from an observer or another run's process on the same domain.
class MatchedPeers {
 public:
  void Update(const eprosima::fastrtps::rtps::InstanceHandle_t& handle, int change) {
    std::lock_guard lock(mutex_);
    if (change > 0) {
      peers_.insert(ParticipantOf(handle));
      ever_.insert(ParticipantOf(handle));
    } else if (change < 0) {
      const auto it = peers_.find(ParticipantOf(handle));
      if (it != peers_.end()) peers_.erase(it);
    }
  }
  bool Contains(const ParticipantId& participant) const {
    std::lock_guard lock(mutex_);
    return peers_.contains(participant);
  }
  /// True if an endpoint of `participant` was matched and none is any more.
  bool Left(const ParticipantId& participant) const {
    std::lock_guard lock(mutex_);
    return ever_.contains(participant) && !peers_.contains(participant);
  }

 private:
  mutable std::mutex mutex_;
  std::multiset<ParticipantId> peers_;
  std::set<ParticipantId> ever_;
};

/// One DomainParticipant with one publisher and one subscriber, the transports of
/// DdsOptions::transport, and the topics created on demand. Deletes everything it created.
class Domain {
 public:
  /// The participant of a kneecosim process ("kneecosim-<process>"): its endpoints are those
  /// the topic table gives `process` (dds/topics.h).
  /// Its run-scoped endpoints are in the partition of run options.run_id, or (no run id yet) in
  /// topics::kJoiningPartition until JoinRun; an observer's read every run's partition.
  Domain(const DdsOptions& options, ProcessSet process);
  /// A participant named `participant_name` that is none of the table's processes (tests).
  Domain(const DdsOptions& options, const std::string& participant_name);
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  /// The topic `name` of type PubSubType (created on first use).
  template <class PubSubType>
  fdds::Topic* GetTopic(const std::string& name) {
    const auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    fdds::TypeSupport type(new PubSubType());
    if (!registered_types_.contains(type.get_type_name())) {
      if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
        throw ProtocolError("DDS: cannot register type " + type.get_type_name());
      }
      registered_types_.insert(type.get_type_name());
    }
    fdds::Topic* topic =
        participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw ProtocolError("DDS: cannot create topic " + name);
    topics_.emplace(name, topic);
    return topic;
  }

  /// The publisher and subscriber of the default partition (the handshake topics, and any
  /// topic outside the table).
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  /// The publisher (subscriber) a table topic is opened on: the run's partition for a
  /// run-scoped topic (topics::Topic::run_scoped), else the default one. An observer reads
  /// every partition.
  fdds::Publisher* PublisherFor(const topics::Topic& topic) const {
    return topic.run_scoped ? run_publisher_ : publisher_;
  }
  fdds::Subscriber* SubscriberFor(const topics::Topic& topic) const {
    return topic.run_scoped ? run_subscriber_ : subscriber_;
  }
  /// Moves the run-scoped endpoints to run `run_id`'s partition (a participant started without
  /// --run-id learns its run from the acknowledgement); Fast DDS matches them again there.
  /// Throws ProtocolError if Fast DDS refuses.
  void JoinRun(const std::string& run_id);
  /// The partition the run-scoped endpoints are in now.
  const std::string& run_partition() const { return run_partition_; }
  fdds::DataWriterQos WriterQos(const EndpointQos& qos) const;
  fdds::DataReaderQos ReaderQos(const EndpointQos& qos) const;
  int domain_id() const { return domain_id_; }
  /// Which process of the topic table this participant is (kNobody: none).
  ProcessSet process() const { return process_; }
  /// Throws ProtocolError unless the topic table lets this process write (or read) `topic`.
  void CheckAllowed(const topics::Topic& topic, bool writer) const;
  /// This process's DDS participant (the GUID prefix of every entity it creates).
  ParticipantId participant_id() const;

  /// The IPv4 unicast addresses a remote kneecosim process announced (its UDPv4 default
  /// locators), found by the host name and pid it puts in its participant user data; empty if
  /// that process was not discovered (or uses no UDP).
  std::vector<std::string> RemoteAddresses(const std::string& host, std::int64_t pid) const;
  /// With security: why Fast DDS refuses an endpoint (" (DDS Security: ...)"); else "".
  std::string RefusalHint() const;
  /// This process's host name as Domain puts it in the participant user data.
  static std::string LocalHostName();

 private:
  Domain(const DdsOptions& options, const std::string& participant_name, ProcessSet process);

  /// Records each discovered participant's addresses (RemoteAddresses).
  class DiscoveryListener final : public fdds::DomainParticipantListener {
   public:
    explicit DiscoveryListener(Domain& domain) : domain_(domain) {}
    void on_participant_discovery(
        fdds::DomainParticipant*,
        eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;

   private:
    Domain& domain_;
  };

  int domain_id_;
  ProcessSet process_ = topics::kNobody;
  DdsTransport transport_;
  std::string identity_;  ///< the certificate's identity, with security
  /// Security on: data-sharing off (it would bypass the encryption of RTPS messages).
  bool secure_ = false;
  DiscoveryListener discovery_listener_{*this};
  mutable std::mutex addresses_mutex_;
  std::map<std::string, std::vector<std::string>> remote_addresses_;  ///< "host pid" -> IPv4s
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::string run_partition_;
  fdds::Publisher* run_publisher_ = nullptr;
  fdds::Subscriber* run_subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  std::set<std::string> registered_types_;
};

/// A DataWriter of one topic that counts its matched readers. `on_change` (if set) is called
/// from a Fast DDS thread whenever the match count changes.
template <class PubSubType>
class Writer final : public fdds::DataWriterListener {
 public:
  using Message = typename PubSubType::type;

  /// A writer of table topic `id`, with its name and QoS; throws ProtocolError if the table does
  /// not let the domain's process write it.
  Writer(Domain& domain, TopicId id, std::function<void()> on_change = {})
      : Writer(domain, Allowed(domain, id).name, topics::TopicOf(id).qos, std::move(on_change),
               domain.PublisherFor(topics::TopicOf(id))) {}
  /// A writer of a topic outside the table (tests), in the default partition.
  Writer(Domain& domain, const std::string& topic, const EndpointQos& qos,
         std::function<void()> on_change = {}, fdds::Publisher* publisher = nullptr)
      : domain_(domain),
        topic_(topic),
        on_change_(std::move(on_change)),
        publisher_(publisher != nullptr ? publisher : domain.publisher()) {
    writer_ = publisher_->create_datawriter(domain_.GetTopic<PubSubType>(topic),
                                            domain_.WriterQos(qos), this);
    if (writer_ == nullptr) {
      throw ProtocolError("DDS: cannot create a writer on " + topic + domain_.RefusalHint());
    }
  }
  ~Writer() override { publisher_->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Throws ProtocolError naming the topic if Fast DDS refuses the sample.
  void Write(Message& message) {
    // DataWriter::write(void*) returns bool in Fast DDS 2.9.
    if (!writer_->write(&message)) {
      throw ProtocolError("DDS: write on " + topic_ +
                          " failed (history full: a reader stopped acknowledging?)");
    }
  }
  /// Readers currently matched.
  int matched() const { return matched_.load(); }
  /// True if a reader of `participant` is matched.
  bool MatchedWith(const ParticipantId& participant) const { return peers_.Contains(participant); }
  /// True once every matched reader has acknowledged every sample, false on timeout.
  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) {
    const eprosima::fastrtps::Duration_t duration(static_cast<double>(timeout.count()) / 1000.0);
    return writer_->wait_for_acknowledgments(duration) == ReturnCode_t::RETCODE_OK;
  }
  const std::string& topic() const { return topic_; }

  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& status) override {
    peers_.Update(status.last_subscription_handle, status.current_count_change);
    matched_ = status.current_count;
    if (on_change_) on_change_();
  }

 private:
  static const topics::Topic& Allowed(const Domain& domain, TopicId id) {
    domain.CheckAllowed(topics::TopicOf(id), true);
    return topics::TopicOf(id);
  }

  Domain& domain_;
  std::string topic_;
  std::function<void()> on_change_;
  fdds::Publisher* publisher_;
  std::atomic<int> matched_{0};
  MatchedPeers peers_;
  fdds::DataWriter* writer_ = nullptr;
};

inline WriterId WriterIdOf(const fdds::SampleInfo& info) {
  return ParticipantOf(info.publication_handle);
}

/// A DataReader of one topic: every valid sample goes to `on_sample` as soon as it arrives
/// (from a Fast DDS thread; it must not block on DDS), match changes to `on_change`.
template <class PubSubType>
class Reader final : public fdds::DataReaderListener {
 public:
  using Message = typename PubSubType::type;

  /// A reader of table topic `id`, with its name and QoS; throws ProtocolError if the table does
  /// not let the domain's process read it.
  Reader(Domain& domain, TopicId id, std::function<void(const Message&)> on_sample,
         std::function<void()> on_change = {})
      : Reader(
            domain, id,
            [on_sample = std::move(on_sample)](const Message& m, const WriterId&) { on_sample(m); },
            std::move(on_change)) {}
  Reader(Domain& domain, TopicId id, std::function<void(const Message&, const WriterId&)> on_sample,
         std::function<void()> on_change = {})
      : Reader(domain, Allowed(domain, id).name, topics::TopicOf(id).qos, std::move(on_sample),
               std::move(on_change), domain.SubscriberFor(topics::TopicOf(id))) {}
  Reader(Domain& domain, const std::string& topic, const EndpointQos& qos,
         std::function<void(const Message&)> on_sample, std::function<void()> on_change = {})
      : Reader(
            domain, topic, qos,
            [on_sample = std::move(on_sample)](const Message& m, const WriterId&) { on_sample(m); },
            std::move(on_change)) {}
  /// As above; `on_sample` also gets the id of the sample's writer. A topic outside the table
  /// (tests) is read in the default partition.
  Reader(Domain& domain, const std::string& topic, const EndpointQos& qos,
         std::function<void(const Message&, const WriterId&)> on_sample,
         std::function<void()> on_change = {}, fdds::Subscriber* subscriber = nullptr)
      : domain_(domain),
        topic_(topic),
        on_sample_(std::move(on_sample)),
        on_change_(std::move(on_change)),
        subscriber_(subscriber != nullptr ? subscriber : domain.subscriber()) {
    reader_ = subscriber_->create_datareader(domain_.GetTopic<PubSubType>(topic),
                                             domain_.ReaderQos(qos), this);
    if (reader_ == nullptr) {
      throw ProtocolError("DDS: cannot create a reader on " + topic + domain_.RefusalHint());
    }
  }
  ~Reader() override { subscriber_->delete_datareader(reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Writers currently matched.
  int matched() const { return matched_.load(); }
  /// True if a writer of `participant` is matched.
  bool MatchedWith(const ParticipantId& participant) const { return peers_.Contains(participant); }
  /// True if a writer of `participant` was matched and none is any more: that process left, or
  /// was silent for its participant lease (kParticipantLease: killed, stopped, cut off). Only
  /// that participant's writers count: when one process dies, another's stay matched.
  bool WriterLeft(const ParticipantId& participant) const { return peers_.Left(participant); }
  const std::string& topic() const { return topic_; }

  /// Records each sample's delivery latency in `trace` (KNEECOSIM_ROUND_TRACE).
  void TraceDelivery(RoundTrace* trace) { trace_.store(trace); }

  void on_data_available(fdds::DataReader* reader) override {
    Message message;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (RoundTrace* trace = trace_.load()) trace->Delivered(info.source_timestamp.to_ns());
      on_sample_(message, WriterIdOf(info));
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    peers_.Update(status.last_publication_handle, status.current_count_change);
    matched_ = status.current_count;
    if (on_change_) on_change_();
  }

 private:
  static const topics::Topic& Allowed(const Domain& domain, TopicId id) {
    domain.CheckAllowed(topics::TopicOf(id), false);
    return topics::TopicOf(id);
  }

  Domain& domain_;
  std::string topic_;
  std::function<void(const Message&, const WriterId&)> on_sample_;
  std::function<void()> on_change_;
  fdds::Subscriber* subscriber_;
  std::atomic<RoundTrace*> trace_{nullptr};  ///< set by the main thread, read by Fast DDS's
  std::atomic<int> matched_{0};
  MatchedPeers peers_;
  fdds::DataReader* reader_ = nullptr;
};

// ---- Conversions between wire types and runtime/messages.h (exact: doubles are copied).

using WireRunId = std::array<char, 64>;
/// `run_id` NUL padded into the wire's char[64] (ValidateRunId has checked its length).
void SetRunId(WireRunId& wire, const std::string& run_id);
std::string GetRunId(const WireRunId& wire);

RoleId ToWire(Role role);
/// Throws ProtocolError on an enumerator this build does not know.
Role FromWire(RoleId role);

/// A leg's waveform (every point a LegState of `waveform.role`) on the wire, and back.
void ToWire(const Waveform& waveform, const std::string& run_id, std::int32_t epoch,
            LegWaveformMsg& message);
/// The crank's waveform on the wire, and back.
void ToWire(const Waveform& waveform, const std::string& run_id, std::int32_t epoch,
            CrankWaveformMsg& message);
/// A restart point with the epoch and roster every participant goes on with, and back.
void ToWire(const RestartPoint& restart, const std::string& run_id, std::int32_t epoch,
            const std::array<WriterId, 3>& roster, RollbackMsg& message);
RestartPoint FromWire(const RollbackMsg& message);
/// The roster of a grant or rollback (the participant of each role, indexed by Role).
std::array<WriterId, 3> RosterFromWire(const std::array<std::uint8_t, 36>& wire);
Waveform FromWire(const LegWaveformMsg& message);
Waveform FromWire(const CrankWaveformMsg& message);

}  // namespace kneecosim::dds_internal
