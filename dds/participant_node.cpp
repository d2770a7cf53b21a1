#include "dds/participant_node.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include "config/scenario_loader.h"
#include "dds/bus.h"
#include "runtime/participant_runner.h"

namespace kneecosim {

using namespace dds_internal;
using Clock = std::chrono::steady_clock;

namespace {

/// How often an unanswered announce or ready is resent.
constexpr std::chrono::milliseconds kResendPeriod{200};
/// How long a finishing participant waits for its last samples to be acknowledged.
constexpr std::chrono::milliseconds kFinalAckTimeout{5000};

std::chrono::milliseconds Seconds(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

std::string LocalHostName() {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) return "unknown-host";
  return host.data();
}

/// The acknowledgement of this process's announce.
struct Acknowledgement {
  std::string run_id;
  bool accepted = false;
  std::string reason;
};

/// A received run configuration.
struct ReceivedConfig {
  std::uint32_t protocol_version = 0;
  std::string build_id;
  std::int64_t step_count = 0;
  std::string scenario_json;
};

/// Every other role: a participant reads the waveforms of both others (their samples, or only
/// their residuals, for the convergence decision), and both read its own.
/// The topic table's process of a role.
ProcessSet ProcessOf(Role role) {
  switch (role) {
    case Role::kLeftLeg:
      return topics::kLeftLeg;
    case Role::kRightLeg:
      return topics::kRightLeg;
    case Role::kCrank:
      return topics::kCrank;
  }
  return topics::kNobody;
}

std::vector<Role> OtherRoles(Role role) {
  std::vector<Role> others;
  for (const Role other : kAllRoles) {
    if (other != role) others.push_back(other);
  }
  return others;
}

}  // namespace

struct DdsParticipantNode::Impl : ParticipantEndpoint {
  /// A received waveform with the epoch it was computed in and its writer.
  struct Unverified {
    std::int32_t epoch = 0;
    Waveform waveform;
    WriterId writer{};
  };
  /// The newest rollback not taken yet by the main thread.
  struct Rollback {
    std::int32_t epoch = 0;
    RestartPoint point;
  };
  Impl(Role role_in, const DdsOptions& options_in)
      : role(role_in),
        options(options_in),
        host(LocalHostName()),
        pid(getpid()),
        domain(options, ProcessOf(role)),
        announce_writer(domain, TopicId::kAnnounce),
        ready_writer(domain, TopicId::kReady, Notifier()),
        done_writer(domain, TopicId::kDone),
        abort_writer(domain, TopicId::kAbort),
        ack_reader(domain, TopicId::kAnnounceAck,
                   [this](const AnnounceAckMsg& m, const WriterId& writer) { OnAck(m, writer); }),
        config_reader(domain, TopicId::kConfig, [this](const RunConfigMsg& m) { OnConfig(m); }),
        grant_reader(
            domain, TopicId::kGrant, [this](const StepGrantMsg& m) { OnGrant(m); }, Notifier()),
        abort_reader(domain, TopicId::kAbort, [this](const AbortMsg& m) { OnAbort(m); }),
        rollback_reader(
            domain, TopicId::kRollback,
            [this](const RollbackMsg& m, const WriterId& writer) { OnRollback(m, writer); },
            Notifier()) {
    if (role == Role::kCrank) {
      crank_writer = std::make_unique<Writer<CrankWaveformMsgPubSubType>>(domain, StateTopic(role),
                                                                          Notifier());
    } else {
      leg_writer =
          std::make_unique<Writer<LegWaveformMsgPubSubType>>(domain, StateTopic(role), Notifier());
    }
  }

  /// The readers of the state topics this role hears (CouplingPlan::HeardRoles), once the run's
  /// scenario is known: Jacobi's left leg never reads the right leg, and in the paper scenario
  /// (k = d = 0) only the right leg reads anyone (the left leg, on the tau link).
  void CreateStateReaders(const Scenario& scenario) {
    plan.emplace(scenario);
    for (const Role input : plan->HeardRoles(role)) {
      if (input == Role::kCrank) {
        crank_reader = std::make_unique<Reader<CrankWaveformMsgPubSubType>>(
            domain, StateTopic(input),
            [this](const CrankWaveformMsg& m, const WriterId& writer) {
              OnState(GetRunId(m.run_id()), m, writer);
            },
            Notifier());
      } else {
        leg_readers[input] = std::make_unique<Reader<LegWaveformMsgPubSubType>>(
            domain, StateTopic(input),
            [this](const LegWaveformMsg& m, const WriterId& writer) {
              OnState(GetRunId(m.run_id()), m, writer);
            },
            Notifier());
      }
    }
    if (trace.on()) {
      if (crank_reader) crank_reader->TraceDelivery(&trace);
      for (auto& [input, reader] : leg_readers) reader->TraceDelivery(&trace);
    }
  }

  /// The other roles that read this role's waveforms.
  std::vector<Role> Readers() const {
    std::vector<Role> readers;
    for (const Role other : OtherRoles(role)) {
      const std::vector<Role> heard = plan->HeardRoles(other);
      if (std::find(heard.begin(), heard.end(), role) != heard.end()) readers.push_back(other);
    }
    return readers;
  }

  std::function<void()> Notifier() {
    return [this] {
      std::lock_guard lock(mutex);
      changed.notify_all();
    };
  }

  // ---- Listener callbacks (Fast DDS threads).

  void OnAck(const AnnounceAckMsg& m, const WriterId& writer) {
    if (FromWire(m.role()) != role || m.pid() != pid || m.host().to_string() != host) return;
    std::lock_guard lock(mutex);
    const std::string ack_run = GetRunId(m.run_id());
    if (!options.run_id.empty() && ack_run != options.run_id) {
      ++foreign_samples;
      return;
    }
    if (!acknowledgement) {
      acknowledgement = Acknowledgement{ack_run, m.accepted(), m.reason().to_string()};
      // From now on this run's abort and samples count, even before the main thread wakes.
      if (m.accepted()) {
        run_id = ack_run;
        orchestrator = writer;
        start_epoch = m.epoch();
      }
    }
    changed.notify_all();
  }

  void OnConfig(const RunConfigMsg& m) {
    std::lock_guard lock(mutex);
    configs[GetRunId(m.run_id())] = ReceivedConfig{m.protocol_version(), m.build_id().to_string(),
                                                   m.step_count(), m.scenario_json()};
    changed.notify_all();
  }

  void OnGrant(const StepGrantMsg& m) {
    std::lock_guard lock(mutex);
    if (run_id.empty() || GetRunId(m.run_id()) != run_id) {
      ++foreign_samples;
      return;
    }
    ++grant_samples;  // a sign of life, even when it grants nothing new (a rejoin is under way)
    auto [it, inserted] = grants.try_emplace(m.epoch(), m.granted_until_step());
    it->second = std::max(it->second, m.granted_until_step());
    if (!rosters.contains(m.epoch())) SetRosterLocked(m.epoch(), RosterFromWire(m.roster()));
    changed.notify_all();
  }

  /// The roster of `epoch` is known (lock held): the samples of that epoch held until now are
  /// kept if they come from the run's own writers.
  void SetRosterLocked(std::int32_t epoch, const std::array<WriterId, 3>& roster) {
    rosters[epoch] = roster;
    std::vector<Unverified> unverified;
    unverified.swap(unverified_samples);
    for (Unverified& sample : unverified) {
      if (sample.epoch == epoch) {
        AcceptLocked(std::move(sample));
      } else {
        unverified_samples.push_back(std::move(sample));
      }
    }
  }

  void OnRollback(const RollbackMsg& m, const WriterId& writer) {
    std::lock_guard lock(mutex);
    if (run_id.empty() || GetRunId(m.run_id()) != run_id || !orchestrator ||
        writer != *orchestrator) {
      ++foreign_samples;
      return;
    }
    if (pending_rollback && pending_rollback->epoch >= m.epoch()) return;
    pending_rollback = Rollback{m.epoch(), FromWire(m)};
    SetRosterLocked(m.epoch(), RosterFromWire(m.roster()));
    changed.notify_all();
  }

  void OnAbort(const AbortMsg& m) {
    std::lock_guard lock(mutex);
    if (run_id.empty() || GetRunId(m.run_id()) != run_id) return;
    if (!abort_reason) {
      abort_reason = fmt::format("run {} aborted by {}: {}", run_id, m.origin().to_string(),
                                 m.reason().to_string());
    }
    changed.notify_all();
  }

  template <class Message>
  void OnState(const std::string& sample_run_id, const Message& message, const WriterId& writer) {
    std::lock_guard lock(mutex);
    if (run_id.empty() || sample_run_id != run_id) {
      ++foreign_samples;
      return;
    }
    Unverified sample{message.epoch(), {}, writer};
    try {
      sample.waveform = FromWire(message);
    } catch (const ProtocolError&) {
      ++unknown_writer_samples;  // an enumerator this build does not know
      return;
    }
    if (sample.epoch < epoch) return;  // computed before a rollback: void
    if (!rosters.contains(sample.epoch)) {
      // Before the grant (or rollback) of its epoch the run's writers are not known: hold it.
      unverified_samples.push_back(std::move(sample));
      return;
    }
    AcceptLocked(std::move(sample));
  }

  /// A waveform of this run (lock held): into the inbox if its writer is the accepted
  /// participant of its role in its epoch, else ignored and counted.
  void AcceptLocked(Unverified sample) {
    if (rosters.at(sample.epoch)[static_cast<std::size_t>(sample.waveform.role)] != sample.writer) {
      ++unknown_writer_samples;
      return;
    }
    inbox.push_back(std::move(sample));
    trace.Notified();
    changed.notify_all();
  }

  // ---- The main thread.

  /// True if the orchestrator that accepted this process left (lock held).
  bool OrchestratorLost() const { return orchestrator && grant_reader.WriterLeft(*orchestrator); }

  /// Throws if the run cannot go on (lock held).
  void ThrowIfOver() const {
    if (stop_reason) throw ProtocolError(*stop_reason);
    if (abort_reason) throw ProtocolError(*abort_reason);
    if (OrchestratorLost()) {
      throw ProtocolError(fmt::format(
          "{}: orchestrator lost: the orchestrator of run {} on DDS domain {} left or was silent "
          "for its {} ms lease (it exited or was killed); giving up",
          RoleName(role), run_id, options.domain_id, kParticipantLease.count()));
    }
  }

  AnnounceMsg MakeAnnounce() const {
    AnnounceMsg m;
    SetRunId(m.run_id(), options.run_id);
    m.step(-1);
    m.role(ToWire(role));
    m.host(host);
    m.pid(pid);
    m.protocol_version(protocol_version);
    m.build_id(build_id);
    return m;
  }

  /// Announces until acknowledged; returns the run id the orchestrator gave.
  void Announce() {
    AnnounceMsg announce = MakeAnnounce();
    const auto deadline = Clock::now() + Seconds(options.join_timeout_s);
    std::unique_lock lock(mutex);
    while (!acknowledgement) {
      ThrowIfOver();
      if (Clock::now() >= deadline) {
        throw ProtocolError(fmt::format(
            "{}: no orchestrator acknowledged it on DDS domain {}{} within {} s; start "
            "kneecosim-orchestrator with the same --domain",
            RoleName(role), options.domain_id,
            options.run_id.empty() ? "" : " for run " + options.run_id, options.join_timeout_s));
      }
      lock.unlock();
      announce_writer.Write(announce);
      lock.lock();
      changed.wait_until(lock, std::min(deadline, Clock::now() + kResendPeriod),
                         [&] { return acknowledgement || stop_reason; });
    }
    if (!acknowledgement->accepted) {
      throw ProtocolError(fmt::format("{}: the orchestrator of run {} refused it: {}",
                                      RoleName(role), acknowledgement->run_id,
                                      acknowledgement->reason));
    }
    run_id = acknowledgement->run_id;
    lock.unlock();
    domain.JoinRun(run_id);  // its run-scoped endpoints, if it was started without --run-id
  }

  ReceivedConfig AwaitConfig() {
    const auto deadline = Clock::now() + Seconds(options.join_timeout_s);
    std::unique_lock lock(mutex);
    while (!configs.contains(run_id)) {
      ThrowIfOver();
      if (changed.wait_until(lock, deadline) == std::cv_status::timeout &&
          !configs.contains(run_id)) {
        throw ProtocolError(
            fmt::format("{}: acknowledged for run {} but no run configuration "
                        "arrived within {} s",
                        RoleName(role), run_id, options.join_timeout_s));
      }
    }
    ReceivedConfig config = configs.at(run_id);
    if (config.protocol_version != protocol_version || config.build_id != build_id) {
      throw ProtocolError(fmt::format(
          "{}: run {} speaks protocol {} (build {}), this participant protocol {} (build {})",
          RoleName(role), run_id, config.protocol_version, config.build_id, protocol_version,
          build_id));
    }
    return config;
  }

  /// The first endpoint that has not matched every peer it needs, or "" when all have.
  std::string Unmatched() const {
    // The participants that hear this role, and the orchestrator, read its waveforms.
    const int expected = static_cast<int>(Readers().size()) + 1;
    const int state_readers = leg_writer ? leg_writer->matched() : crank_writer->matched();
    if (state_readers < expected) {
      return fmt::format("writer of {} has {} of {} readers", topics::TopicName(StateTopic(role)),
                         state_readers, expected);
    }
    if (crank_reader && crank_reader->matched() < 1) {
      return fmt::format("reader of {} has no writer", crank_reader->topic());
    }
    for (const auto& [input, reader] : leg_readers) {
      if (reader->matched() < 1) return fmt::format("reader of {} has no writer", reader->topic());
    }
    if (grant_reader.matched() < 1)
      return fmt::format("reader of {} has no writer", topics::TopicName(TopicId::kGrant));
    if (rollback_reader.matched() < 1) {
      return fmt::format("reader of {} has no writer", topics::TopicName(TopicId::kRollback));
    }
    if (ready_writer.matched() < 1)
      return fmt::format("writer of {} has no reader", topics::TopicName(TopicId::kReady));
    // Counts can be met by an observer or by another run's orchestrator on the domain: the
    // endpoints towards the orchestrator must have matched the one that accepted us.
    if (orchestrator) {
      const bool state_matched = leg_writer ? leg_writer->MatchedWith(*orchestrator)
                                            : crank_writer->MatchedWith(*orchestrator);
      if (!state_matched) {
        return fmt::format("writer of {} has not matched the orchestrator",
                           topics::TopicName(StateTopic(role)));
      }
      if (!grant_reader.MatchedWith(*orchestrator)) {
        return fmt::format("reader of {} has not matched the orchestrator",
                           topics::TopicName(TopicId::kGrant));
      }
      if (!rollback_reader.MatchedWith(*orchestrator)) {
        return fmt::format("reader of {} has not matched the orchestrator",
                           topics::TopicName(TopicId::kRollback));
      }
      if (!ready_writer.MatchedWith(*orchestrator)) {
        return fmt::format("writer of {} has not matched the orchestrator",
                           topics::TopicName(TopicId::kReady));
      }
    }
    return "";
  }

  /// Once the roster is known (lock held): the first state endpoint that has not matched the
  /// run's own peer, or "". State is VOLATILE: published before the peer's reader matched, it
  /// would be lost to it.
  std::string UnmatchedPeers(std::int32_t roster_epoch) const {
    for (const Role reader : Readers()) {
      const ParticipantId& peer = rosters.at(roster_epoch)[static_cast<std::size_t>(reader)];
      const bool matched =
          leg_writer ? leg_writer->MatchedWith(peer) : crank_writer->MatchedWith(peer);
      if (!matched) {
        return fmt::format("writer of {} has not matched the {}'s reader",
                           topics::TopicName(StateTopic(role)), RoleName(reader));
      }
    }
    for (const Role input : plan->HeardRoles(role)) {
      const ParticipantId& peer = rosters.at(roster_epoch)[static_cast<std::size_t>(input)];
      const bool matched = input == Role::kCrank ? crank_reader->MatchedWith(peer)
                                                 : leg_readers.at(input)->MatchedWith(peer);
      if (!matched) {
        return fmt::format("reader of {} has not matched the {}'s writer",
                           topics::TopicName(StateTopic(input)), RoleName(input));
      }
    }
    return "";
  }

  /// Waits until every endpoint is matched, then sends ready until the first grant arrives.
  void AwaitStart() {
    const auto deadline = Clock::now() + Seconds(options.join_timeout_s);
    std::unique_lock lock(mutex);
    while (!Unmatched().empty()) {
      ThrowIfOver();
      if (changed.wait_until(lock, deadline) == std::cv_status::timeout && !Unmatched().empty()) {
        throw ProtocolError(fmt::format(
            "{}: not every peer of run {} was discovered within {} s: {} (is every participant "
            "running on DDS domain {} with the same --dds-transport?)",
            RoleName(role), run_id, options.join_timeout_s, Unmatched(), options.domain_id));
      }
    }
    ReadyMsg ready;
    SetRunId(ready.run_id(), run_id);
    ready.step(-1);
    ready.role(ToWire(role));
    ready.host(host);
    ready.pid(pid);
    // A replacement (or a resumed run's participant) starts at the epoch of its acknowledgement,
    // from that epoch's rollback (AwaitChange takes it first).
    while (!grants.contains(start_epoch)) {
      ThrowIfOver();
      if (Clock::now() >= deadline) {
        throw ProtocolError(
            fmt::format("{}: ready for run {} but the orchestrator did not start it within {} s",
                        RoleName(role), run_id, options.join_timeout_s));
      }
      lock.unlock();
      ready_writer.Write(ready);
      lock.lock();
      changed.wait_until(lock, std::min(deadline, Clock::now() + kResendPeriod), [&] {
        return grants.contains(start_epoch) || stop_reason || abort_reason || OrchestratorLost();
      });
    }
    AwaitPeersLocked(lock, "started", start_epoch);
  }

  /// The grant (or rollback) of the current epoch brought its roster: publishes no state
  /// before the run's own peers matched (lock held).
  void AwaitPeersLocked(std::unique_lock<std::mutex>& lock, const char* what,
                        std::int32_t roster_epoch) {
    const auto deadline = Clock::now() + Seconds(options.join_timeout_s);
    while (!UnmatchedPeers(roster_epoch).empty()) {
      ThrowIfOver();
      if (changed.wait_until(lock, deadline) == std::cv_status::timeout &&
          !UnmatchedPeers(roster_epoch).empty()) {
        throw ProtocolError(fmt::format(
            "{}: run {} {} but not every peer of the roster matched within {} s: {}",
            RoleName(role), run_id, what, options.join_timeout_s, UnmatchedPeers(roster_epoch)));
      }
    }
  }

  // ---- ParticipantEndpoint

  void Publish(const Waveform& waveform) override {
    trace.PublishBegins();
    if (waveform.role == Role::kCrank) {
      ToWire(waveform, run_id, epoch, crank_message);
      crank_writer->Write(crank_message);
    } else {
      ToWire(waveform, run_id, epoch, leg_message);
      leg_writer->Write(leg_message);
    }
    trace.PublishEnds();
    if (!waveform.points.empty()) last_published_step = StepOf(waveform.points.back());
  }

  /// The grant of the current epoch (lock held; -2: none yet).
  std::int64_t GrantLocked() const {
    const auto it = grants.find(epoch);
    return it == grants.end() ? -2 : it->second;
  }

  EndpointChange AwaitChange(
      WaveformStore& store,
      const std::function<std::string(std::int64_t granted)>& waiting) override {
    auto deadline = Clock::now() + Seconds(options.step_timeout_s);
    std::uint64_t seen_grant_samples = grant_samples;
    std::vector<Unverified> arrived;
    bool waited = false;  // for the round trace's wake-up latency
    std::unique_lock lock(mutex);
    while (true) {
      ThrowIfOver();
      if (pending_rollback && pending_rollback->epoch > epoch) {
        // Every participant goes back to the restart point: what was computed since is void.
        EndpointChange change;
        epoch = pending_rollback->epoch;
        change.restart = std::move(pending_rollback->point);
        pending_rollback.reset();
        std::erase_if(inbox, [&](const Unverified& sample) { return sample.epoch < epoch; });
        std::erase_if(unverified_samples,
                      [&](const Unverified& sample) { return sample.epoch < epoch; });
        ++rollbacks;
        AwaitPeersLocked(lock, "rolled back", epoch);
        seen_grant = GrantLocked();
        change.granted = seen_grant;
        return change;
      }
      // A replacement does nothing before its rollback: what it hears of earlier epochs (the
      // durable grant among them) is not its run any more.
      const bool rolled_back = epoch >= start_epoch;
      const bool news = std::any_of(inbox.begin(), inbox.end(), [&](const Unverified& sample) {
        return sample.epoch == epoch;
      });
      if (rolled_back && (news || GrantLocked() != seen_grant)) {
        for (Unverified& sample : inbox) {
          if (sample.epoch == epoch) arrived.push_back(std::move(sample));
        }
        // Later epochs wait for their rollback; earlier ones are void.
        std::erase_if(inbox, [&](const Unverified& sample) { return sample.epoch <= epoch; });
        seen_grant = GrantLocked();
        if (waited) trace.Woke();
        lock.unlock();
        for (const Unverified& sample : arrived) store.Insert(sample.waveform);
        trace.AwaitReturned();
        return {seen_grant, std::nullopt};
      }
      if (grant_samples != seen_grant_samples) {
        // The orchestrator is there (it resends its grant while a participant rejoins).
        seen_grant_samples = grant_samples;
        deadline = Clock::now() + Seconds(options.step_timeout_s);
      }
      const bool woken = changed.wait_until(lock, deadline, [&] {
        const bool usable = epoch >= start_epoch &&
                            (GrantLocked() != seen_grant ||
                             std::any_of(inbox.begin(), inbox.end(), [&](const Unverified& sample) {
                               return sample.epoch == epoch;
                             }));
        return usable || grant_samples != seen_grant_samples ||
               (pending_rollback && pending_rollback->epoch > epoch) || stop_reason ||
               abort_reason || OrchestratorLost();
      });
      waited = true;
      if (woken) continue;
      throw ProtocolError(fmt::format("{}: waited {} s in run {} for {}", RoleName(role),
                                      options.step_timeout_s, run_id, waiting(seen_grant)));
    }
  }

  void PublishAbort(const std::string& reason) {
    if (run_id.empty()) return;
    {
      // An abort received is not passed on: its origin told everyone already, and a relayed
      // copy could reach the orchestrator first and hide the origin.
      std::lock_guard lock(mutex);
      if (abort_reason) return;
    }
    AbortMsg message;
    SetRunId(message.run_id(), run_id);
    message.step(last_published_step);
    message.origin(RoleName(role));
    message.reason(reason.substr(0, 1000));
    try {
      abort_writer.Write(message);
      // Short: a peer that does not acknowledge is gone or going (the survivors must be out
      // within 2 s of a crash), and everyone also notices this process's lease ending.
      abort_writer.WaitForAcknowledgments(std::chrono::milliseconds(500));
    } catch (const std::exception&) {
      // Best effort: the orchestrator also notices this participant's liveliness ending.
    }
  }

  const Role role;
  const DdsOptions options;
  const std::string host;
  const int pid;
  // What this process announces (SetIdentityForTest may change them before Run).
  std::uint32_t protocol_version = kProtocolVersion;
  std::string build_id = BuildId();

  // Shared with the listener threads, guarded by `mutex`.
  std::mutex mutex;
  std::condition_variable changed;
  /// KNEECOSIM_ROUND_TRACE (dds/round_trace.h): before the readers, which use it; Notified and
  /// Woke under `mutex`.
  RoundTrace trace;
  std::optional<Acknowledgement> acknowledgement;
  std::map<std::string, ReceivedConfig> configs;
  std::string run_id;
  /// The greatest grant of each epoch, and how many grant samples came (signs of life).
  std::map<std::int32_t, std::int64_t> grants;
  std::uint64_t grant_samples = 0;
  std::optional<std::string> abort_reason, stop_reason;
  std::vector<Unverified> inbox;
  std::optional<Rollback> pending_rollback;
  std::int32_t start_epoch = 0;  ///< from the acknowledgement
  /// The epoch the main thread works in (written by it under the lock; read by the listeners).
  std::int32_t epoch = 0;
  std::int64_t rollbacks = 0;
  std::int64_t foreign_samples = 0;
  std::int64_t unknown_writer_samples = 0;
  /// The accepted participant of each role in each epoch (from its grant or rollback).
  std::map<std::int32_t, std::array<WriterId, 3>> rosters;
  /// The participant of the orchestrator that accepted this process (from its acknowledgement).
  std::optional<ParticipantId> orchestrator;
  std::vector<Unverified> unverified_samples;
  std::optional<CouplingPlan> plan;  ///< from the run's scenario (main thread, before stepping)
  // Main thread only.
  std::int64_t last_published_step = -1;
  std::int64_t seen_grant = -2;  ///< the grant of the epoch AwaitChange last returned
  LegWaveformMsg leg_message;    ///< reused: a waveform sample is up to 1001 points
  CrankWaveformMsg crank_message;

  // DDS entities: declared after the state their listeners touch, so they are destroyed first
  // and no listener runs on destroyed state.
  Domain domain;
  Writer<AnnounceMsgPubSubType> announce_writer;
  Writer<ReadyMsgPubSubType> ready_writer;
  Writer<StepDoneMsgPubSubType> done_writer;
  Writer<AbortMsgPubSubType> abort_writer;
  std::unique_ptr<Writer<LegWaveformMsgPubSubType>> leg_writer;
  std::unique_ptr<Writer<CrankWaveformMsgPubSubType>> crank_writer;
  Reader<AnnounceAckMsgPubSubType> ack_reader;
  Reader<RunConfigMsgPubSubType> config_reader;
  Reader<StepGrantMsgPubSubType> grant_reader;
  Reader<AbortMsgPubSubType> abort_reader;
  Reader<RollbackMsgPubSubType> rollback_reader;
  std::map<Role, std::unique_ptr<Reader<LegWaveformMsgPubSubType>>> leg_readers;
  std::unique_ptr<Reader<CrankWaveformMsgPubSubType>> crank_reader;
};

DdsParticipantNode::DdsParticipantNode(Role role, const DdsOptions& options)
    : impl_(std::make_unique<Impl>(role, options)) {}

DdsParticipantNode::~DdsParticipantNode() = default;

void DdsParticipantNode::SetIdentityForTest(std::uint32_t protocol_version,
                                            const std::string& build_id) {
  impl_->protocol_version = protocol_version;
  impl_->build_id = build_id;
}

void DdsParticipantNode::RequestStop(const std::string& reason) {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->stop_reason) impl_->stop_reason = reason;
  impl_->changed.notify_all();
}

ParticipantRunSummary DdsParticipantNode::Run(const ParticipantFactory& factory) {
  Impl& impl = *impl_;
  try {
    impl.Announce();
    const ReceivedConfig config = impl.AwaitConfig();
    const Scenario scenario =
        ScenarioFromJson(config.scenario_json, "the run configuration of run " + impl.run_id);
    if (scenario.StepCount() != config.step_count) {
      throw ProtocolError(fmt::format("run {}: configuration says {} steps, its scenario {}",
                                      impl.run_id, config.step_count, scenario.StepCount()));
    }
    std::unique_ptr<Participant> participant = factory(scenario);
    impl.CreateStateReaders(scenario);
    impl.AwaitStart();
    RunParticipant(*participant, impl, scenario);

    StepDoneMsg done;
    SetRunId(done.run_id(), impl.run_id);
    done.step(config.step_count);
    done.role(ToWire(impl.role));
    {
      std::lock_guard lock(impl.mutex);
      done.foreign_samples(impl.foreign_samples);
      done.unknown_writer_samples(impl.unknown_writer_samples);
      done.epoch(impl.epoch);
    }
    impl.done_writer.Write(done);
    // Every state sample must reach its readers before this process exits.
    if (impl.leg_writer) impl.leg_writer->WaitForAcknowledgments(kFinalAckTimeout);
    if (impl.crank_writer) impl.crank_writer->WaitForAcknowledgments(kFinalAckTimeout);
    impl.done_writer.WaitForAcknowledgments(kFinalAckTimeout);
    impl.trace.Write(RoleName(impl.role));
    std::lock_guard lock(impl.mutex);
    return {impl.run_id, config.step_count, impl.foreign_samples, impl.unknown_writer_samples};
  } catch (const std::exception& error) {
    impl.PublishAbort(error.what());
    throw;
  }
}

}  // namespace kneecosim
