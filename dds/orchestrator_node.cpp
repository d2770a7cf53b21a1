#include "dds/orchestrator_node.h"

#include <fmt/format.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <tuple>

#include "config/scenario_loader.h"
#include "dds/bus.h"
#include "runtime/orchestrator_loop.h"
#include "runtime/trajectory.h"
#include "runtime/window_driver.h"

namespace kneecosim {

using namespace dds_internal;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::chrono::milliseconds kDoneTimeout{5000};
/// How long a refusal that ends the run waits for the refused process's reader, and then for
/// its acknowledgement.
constexpr std::chrono::milliseconds kRefusalDeliveryTimeout{2000};
/// Two of the participants' announce resend periods (200 ms): every participant already on the
/// domain announces within it (docs/faults.md, duplicate role).
constexpr std::chrono::milliseconds kRosterSettle{400};
/// A second process of a role during the run is answered only after this long: a restarted
/// participant can announce before its predecessor's lease (kParticipantLease) has run out.
constexpr std::chrono::milliseconds kReplacementGrace{2500};

std::chrono::milliseconds Seconds(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

/// One received announce.
struct Announcement {
  Role role;
  std::string host;
  std::int64_t pid;
  std::uint32_t protocol_version;
  std::string build_id;
  WriterId writer;  ///< the announcing process's DDS participant
};

}  // namespace

struct DdsOrchestrator::Impl final : OrchestratorEndpoint {
  Impl(const DdsOptions& options_in, const Scenario& scenario_in, std::int64_t window)
      : options(options_in),
        scenario(scenario_in),
        grant_lead(window),
        domain(options, topics::kOrchestrator),
        config_writer(domain, TopicId::kConfig),
        ack_writer(domain, TopicId::kAnnounceAck, Notifier()),
        grant_writer(domain, TopicId::kGrant, Notifier()),
        abort_writer(domain, TopicId::kAbort),
        rollback_writer(domain, TopicId::kRollback),
        announce_reader(
            domain, TopicId::kAnnounce,
            [this](const AnnounceMsg& m, const WriterId& w) { OnAnnounce(m, w); },
            [this] {
              std::lock_guard lock(mutex);
              last_announce_match = Clock::now();
              ++events;
              changed.notify_all();
            }),
        ready_reader(domain, TopicId::kReady, [this](const ReadyMsg& m) { OnReady(m); }),
        done_reader(domain, TopicId::kDone, [this](const StepDoneMsg& m) { OnDone(m); }),
        abort_reader(domain, TopicId::kAbort, [this](const AbortMsg& m) { OnAbort(m); }),
        left_reader(
            domain, TopicId::kLeftLegState,
            [this](const LegWaveformMsg& m, const WriterId& w) { OnRecord(m, w); }, Notifier()),
        right_reader(
            domain, TopicId::kRightLegState,
            [this](const LegWaveformMsg& m, const WriterId& w) { OnRecord(m, w); }, Notifier()),
        crank_reader(
            domain, TopicId::kCrankState,
            [this](const CrankWaveformMsg& m, const WriterId& w) { OnRecord(m, w); }, Notifier()) {
    RunConfigMsg config;
    SetRunId(config.run_id(), options.run_id);
    config.step(-1);
    config.protocol_version(kProtocolVersion);
    config.build_id(BuildId());
    config.step_count(scenario.StepCount());
    config.scenario_json(ScenarioToJson(scenario));
    config_writer.Write(config);
  }

  std::function<void()> Notifier() {
    return [this] {
      std::lock_guard lock(mutex);
      ++events;
      changed.notify_all();
    };
  }

  // ---- Listener callbacks (Fast DDS threads).

  bool OursLocked(const WireRunId& wire) {
    if (GetRunId(wire) == options.run_id) return true;
    ++foreign_samples;
    return false;
  }

  /// A record sample of `role` from a process other than the accepted one (lock held): ignored
  /// and counted, whatever run id it carries.
  bool UnknownWriterLocked(Role role, const WriterId& writer) {
    const auto it = accepted_writers.find(role);
    if (it != accepted_writers.end() && it->second == writer) return false;
    ++unknown_writer_samples;
    return true;
  }

  void OnAnnounce(const AnnounceMsg& m, const WriterId& writer) {
    std::lock_guard lock(mutex);
    const std::string requested = GetRunId(m.run_id());
    if (!requested.empty() && requested != options.run_id) {
      ++foreign_samples;
      return;
    }
    announces.push_back(Announcement{FromWire(m.role()), m.host().to_string(), m.pid(),
                                     m.protocol_version(), m.build_id().to_string(), writer});
    ++events;
    changed.notify_all();
  }

  void OnReady(const ReadyMsg& m) {
    std::lock_guard lock(mutex);
    if (!OursLocked(m.run_id())) return;
    ready.insert({FromWire(m.role()), DescribeProcess(m.host().to_string(), m.pid())});
    ++events;
    changed.notify_all();
  }

  void OnDone(const StepDoneMsg& m) {
    std::lock_guard lock(mutex);
    if (!OursLocked(m.run_id()) || m.epoch() != epoch) return;
    done.insert(FromWire(m.role()));
    participants_ignored[FromWire(m.role())] =
        IgnoredSamples{m.foreign_samples(), m.unknown_writer_samples()};
    ++events;
    changed.notify_all();
  }

  void OnAbort(const AbortMsg& m) {
    std::lock_guard lock(mutex);
    if (GetRunId(m.run_id()) != options.run_id || m.origin().to_string() == "orchestrator") return;
    if (!abort_reason) {
      abort_reason = fmt::format("{} aborted run {} at step {}: {}", m.origin().to_string(),
                                 options.run_id, m.step(), m.reason().to_string());
    }
    ++events;
    changed.notify_all();
  }

  template <class Message>
  void OnRecord(const Message& m, const WriterId& writer) {
    std::lock_guard lock(mutex);
    if (!OursLocked(m.run_id())) return;
    Waveform waveform;
    try {
      waveform = FromWire(m);
    } catch (const ProtocolError&) {
      ++unknown_writer_samples;
      return;
    }
    if (UnknownWriterLocked(waveform.role, writer)) return;
    if (m.epoch() != epoch) return;  // computed before the latest rollback: void
    const Role role = waveform.role;
    const std::int64_t last = waveform.points.empty() ? -1 : StepOf(waveform.points.back());
    inbox.push_back(std::move(waveform));
    Recorded(role, last);
  }

  /// True if every role has sent its samples up to `row` (lock held).
  bool AllRecordedFrom(std::int64_t row) const {
    return latest_step.size() == 3 &&
           std::all_of(latest_step.begin(), latest_step.end(),
                       [&](const auto& entry) { return entry.second >= row; });
  }

  /// `role` has sent its states up to `step` (lock held).
  void Recorded(Role role, std::int64_t step) {
    auto& latest = latest_step[role];
    // A later iteration of a window the role has sent before does not wake the main thread:
    // the next window's first sample will (a role sends it only once the window converged),
    // and so will the done messages at the end. Three wakes a window instead of three an
    // iteration leave the two cores to the participants.
    // The last window has no next one: each of its iterations may be the converged one.
    const bool newer = step > latest || step >= scenario.StepCount();
    latest = std::max(latest, step);
    if (!newer) return;
    // Wake the main thread only once row `wake_row` is complete (samples of one writer arrive
    // in order): it regrants every half window, so it wakes once per half window, not three
    // times per step, leaving the two cores to the participants.
    if (AllRecordedFrom(wake_row)) {
      ++events;
      changed.notify_all();
    }
  }

  // ---- The main thread.

  const Reader<LegWaveformMsgPubSubType>* LegReader(Role role) const {
    return role == Role::kLeftLeg ? &left_reader : &right_reader;
  }
  /// The joined participants whose state writer left before they were done (lock held).
  std::vector<Role> LostParticipants() const {
    std::vector<Role> lost;
    for (const auto& [role, participant] : roster.joined()) {
      // A participant whose last sample is in has nothing more to give: its exit is no loss.
      const auto latest = latest_step.find(role);
      const bool finished = done.contains(role) ||
                            (latest != latest_step.end() && latest->second >= scenario.StepCount());
      if (finished) continue;
      const ParticipantId& process = accepted_writers.at(role);
      const bool left = role == Role::kCrank ? crank_reader.WriterLeft(process)
                                             : LegReader(role)->WriterLeft(process);
      if (left) lost.push_back(role);
    }
    return lost;
  }

  /// Throws on a stop request or a participant's abort (lock held).
  void ThrowIfStopped() const {
    if (stop_reason) throw ProtocolError(*stop_reason);
    if (abort_reason) throw ProtocolError(*abort_reason);
  }

  /// "lost left_leg (host pid 12): it left or was silent ...; last complete trajectory row: ..."
  std::string LostMessage(Role lost) const {
    const JoinedParticipant& p = roster.joined().at(lost);
    const std::string last_row = complete_rows > 0
                                     ? fmt::format("step {} (t = {:.6g} s)", complete_rows - 1,
                                                   scenario.TimeAt(complete_rows - 1))
                                     : std::string("none (the run had not started)");
    return fmt::format(
        "lost {} ({}): it left or was silent for its {} ms lease (it exited or was killed); "
        "last complete trajectory row: {}",
        RoleName(lost), DescribeProcess(p.host, p.pid), kParticipantLease.count(), last_row);
  }

  void ThrowIfOver() const {
    ThrowIfStopped();
    if (const std::vector<Role> lost = LostParticipants(); !lost.empty()) {
      throw ProtocolError(
          fmt::format("{}; run {} stopped", LostMessage(lost.front()), options.run_id));
    }
  }

  /// `last_word`: the run ends after this answer (a refusal while joining), so the refused
  /// process must hear why rather than wait out its join timeout: the answer waits (bounded)
  /// until its reader has matched our writer (an announce can arrive before that, and a sample
  /// written to no reader is lost; seen in CI under load), and for its acknowledgement after.
  void Acknowledge(const Announcement& a, bool accepted, const std::string& reason,
                   bool last_word = false) {
    if (last_word) {
      std::unique_lock lock(mutex);
      changed.wait_for(lock, kRefusalDeliveryTimeout,
                       [&] { return ack_writer.MatchedWith(a.writer); });
    }
    AnnounceAckMsg ack;
    SetRunId(ack.run_id(), options.run_id);
    ack.step(-1);
    ack.role(ToWire(a.role));
    ack.host(a.host);
    ack.pid(static_cast<std::int32_t>(a.pid));
    ack.accepted(accepted);
    ack.epoch(join_epoch);
    ack.reason(reason.substr(0, 1000));
    ack_writer.Write(ack);
    if (last_word) ack_writer.WaitForAcknowledgments(kRefusalDeliveryTimeout);
  }

  /// Announces are answered by the roster (runtime/roster.h; lock NOT held). While joining, a
  /// refused participant fails the run; once stepping, a late duplicate is only refused; while
  /// rejoining, the lost roles' replacements are accepted.

  /// A refusal during the run: said on stderr and kept for run.json.
  void RefuseLate(const Announcement& a, const std::string& reason) {
    Acknowledge(a, false, reason);
    fmt::print(stderr, "kneecosim-orchestrator: refused {} ({}): {}\n", RoleName(a.role),
               DescribeProcess(a.host, a.pid), reason);
    refused.push_back(
        {{"role", RoleName(a.role)}, {"host", a.host}, {"pid", a.pid}, {"reason", reason}});
  }

  void HandleAnnouncements(std::deque<Announcement> pending, RosterPhase phase) {
    const bool joining = phase == RosterPhase::kJoining;
    std::optional<std::string> failure;
    for (const Announcement& a : pending) {
      const RosterAnswer answer = roster.Answer(
          {a.role, a.host, a.pid, a.protocol_version, a.build_id}, phase, Clock::now());
      switch (answer.kind) {
        case RosterAnswer::Kind::kAccepted: {
          {
            std::lock_guard lock(mutex);
            accepted_writers[a.role] = a.writer;
            last_accept = Clock::now();
          }
          Acknowledge(a, true, "");
          break;
        }
        case RosterAnswer::Kind::kAcceptedAgain:
          Acknowledge(a, true, "");  // a resend crossed our acknowledgement
          break;
        case RosterAnswer::Kind::kNotYet:
          break;  // it announces again
        case RosterAnswer::Kind::kRefused:
          if (joining) {
            Acknowledge(a, false, answer.reason, /*last_word=*/true);
            if (!failure) failure = answer.failure;
          } else {
            RefuseLate(a, answer.reason);
          }
          break;
      }
    }
    if (failure) throw ProtocolError(*failure);
  }

  /// What Join still waits for, or "" (lock held).
  std::string JoinMissing() const {
    std::vector<std::string> missing, not_ready;
    for (const Role role : kAllRoles) {
      const auto it = roster.joined().find(role);
      if (it == roster.joined().end()) {
        missing.push_back(RoleName(role));
      } else if (!ready.contains({role, DescribeProcess(it->second.host, it->second.pid)})) {
        not_ready.push_back(RoleName(role));
      }
    }
    if (!missing.empty()) return fmt::format("missing {}", fmt::join(missing, ", "));
    if (!not_ready.empty()) return fmt::format("not ready: {}", fmt::join(not_ready, ", "));
    for (const Role role : kAllRoles) {
      const int matched =
          role == Role::kCrank ? crank_reader.matched() : LegReader(role)->matched();
      if (matched < 1)
        return fmt::format("reader of {} has no writer", topics::TopicName(StateTopic(role)));
    }
    if (grant_writer.matched() < 3) {
      return fmt::format("writer of {} has {} of 3 readers", topics::TopicName(TopicId::kGrant),
                         grant_writer.matched());
    }
    // Counts can be met by an observer or another run's process: each joined process's own
    // endpoints must be among them.
    for (const Role role : kAllRoles) {
      const ParticipantId& process = accepted_writers.at(role);
      const bool record_matched = role == Role::kCrank ? crank_reader.MatchedWith(process)
                                                       : LegReader(role)->MatchedWith(process);
      if (!record_matched) {
        return fmt::format("reader of {} has not matched the {}",
                           topics::TopicName(StateTopic(role)), RoleName(role));
      }
      if (!grant_writer.MatchedWith(process)) {
        return fmt::format("writer of {} has not matched the {}",
                           topics::TopicName(TopicId::kGrant), RoleName(role));
      }
    }
    return "";
  }

  std::vector<JoinedParticipant> Join(bool resume) {
    if (resume) epoch = join_epoch = 1;  // everyone starts from the rollback Step publishes
    const auto deadline = Clock::now() + Seconds(options.join_timeout_s);
    std::unique_lock lock(mutex);
    while (true) {
      std::deque<Announcement> pending;
      pending.swap(announces);
      if (!pending.empty()) {
        lock.unlock();
        HandleAnnouncements(std::move(pending), RosterPhase::kJoining);
        lock.lock();
        continue;
      }
      ThrowIfOver();
      // The roster is fixed only once every process already on the domain has been heard: a
      // full settle period (two announce periods) after the last acceptance and after the last
      // announce writer matched. A second process of a role that was there before the run
      // started thus always fails the run instead of losing a race to the first.
      const auto settled_at = std::max(last_accept, last_announce_match) + kRosterSettle;
      if (JoinMissing().empty() && Clock::now() >= settled_at) break;
      const std::uint64_t seen = events;
      const auto wake_at = JoinMissing().empty() ? std::min(settled_at, deadline) : deadline;
      if (!changed.wait_until(lock, wake_at, [&] { return events != seen || stop_reason; }) &&
          wake_at == settled_at) {
        continue;  // settled: checked above
      }
      if (Clock::now() >= deadline && events == seen && !stop_reason) {
        if (!announces.empty()) continue;
        throw ProtocolError(fmt::format(
            "join timeout: after {} s run {} on DDS domain {} is {} (start "
            "kneecosim-left-leg, kneecosim-right-leg and kneecosim-crank with --domain {})",
            options.join_timeout_s, options.run_id, options.domain_id, JoinMissing(),
            options.domain_id));
      }
    }
    std::vector<JoinedParticipant> participants;
    for (const Role role : kAllRoles) participants.push_back(roster.joined().at(role));
    return participants;
  }

  /// The roster of the current epoch (lock NOT held).
  std::array<WriterId, 3> RosterWriters() {
    std::lock_guard lock(mutex);
    std::array<WriterId, 3> roster{};
    for (const Role role : kAllRoles)
      roster[static_cast<std::size_t>(role)] = accepted_writers.at(role);
    return roster;
  }

  void Grant(std::int64_t until_step) override {
    StepGrantMsg grant;
    SetRunId(grant.run_id(), options.run_id);
    grant.granted_until_step(until_step);
    grant.epoch(epoch);
    {
      std::lock_guard lock(mutex);
      for (const Role role : kAllRoles) {
        const WriterId& writer = accepted_writers.at(role);
        std::copy(writer.begin(), writer.end(),
                  grant.roster().begin() + static_cast<std::size_t>(role) * writer.size());
      }
    }
    grant_writer.Write(grant);
    ++grants;
  }

  /// Every participant goes on from `point` in a new epoch: the rollback, then its first grant
  /// (lock NOT held). Waveforms of earlier epochs are void from now on.
  void PublishRollback(const RestartPoint& point, std::int32_t new_epoch) {
    {
      std::lock_guard lock(mutex);
      epoch = new_epoch;
      inbox.clear();
      latest_step.clear();
      done.clear();
    }
    ToWire(point, options.run_id, new_epoch, RosterWriters(), rollback_message);
    rollback_writer.Write(rollback_message);
  }

  /// Replaces the lost participants (lock held on entry and exit): waits for a process of each
  /// lost role to announce (refusing any other), to be ready and matched, then rolls every
  /// participant back to the newest restart point. Throws ProtocolError when the restarts are
  /// used up or no replacement came within options.rejoin_timeout_s.
  void Rejoin(std::unique_lock<std::mutex>& lock, std::vector<Role> lost,
              const RecorderCheckpoint* checkpoint, std::int64_t granted,
              nlohmann::ordered_json& extra) {
    const auto detected = Clock::now();
    const auto unix_now = [] {
      return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
          .count();
    };
    const double detected_unix_s = unix_now();
    const std::int64_t reached = complete_rows - 1;
    struct Replaced {
      Role role;
      JoinedParticipant before;
      std::string loss;  ///< LostMessage at the time
      WriterId writer;   ///< the lost process's DDS participant
    };
    std::vector<Replaced> replaced;
    const auto take = [&](const std::vector<Role>& roles) {
      for (const Role role : roles) {
        const std::string loss = LostMessage(role);
        const JoinedParticipant before = roster.Lose(role, loss);  // throws: no restart left
        fmt::print(stderr,
                   "kneecosim-orchestrator: {}; waiting up to {} s for a new {} (restart {} of "
                   "{})\n",
                   loss, options.rejoin_timeout_s, RoleName(role), roster.restarts_used(),
                   options.restarts);
        replaced.push_back({role, before, loss, accepted_writers.at(role)});
      }
    };
    take(lost);
    join_epoch = epoch + 1;
    const auto deadline = detected + Seconds(options.rejoin_timeout_s);
    auto keepalive = Clock::now();
    while (true) {
      std::deque<Announcement> pending;
      pending.swap(announces);
      if (!pending.empty()) {
        lock.unlock();
        HandleAnnouncements(std::move(pending), RosterPhase::kRejoining);
        lock.lock();
        continue;
      }
      ThrowIfStopped();
      // A survivor may be lost meanwhile too: it is replaced in the same rollback.
      // (Lost roles are out of `joined`: a role reported here is a new loss, a replacement too.)
      if (const std::vector<Role> more = LostParticipants(); !more.empty()) {
        take(more);
        continue;
      }
      // A lost process that was only silent (stopped, starved of CPU) and is back before a
      // replacement came takes its own place: it rolls back like everyone else.
      for (const Replaced& r : replaced) {
        if (roster.joined().contains(r.role)) continue;
        const ParticipantId& process = accepted_writers.at(r.role);
        const bool back = r.role == Role::kCrank ? crank_reader.MatchedWith(process)
                                                 : LegReader(r.role)->MatchedWith(process);
        if (back && process == r.writer) {
          fmt::print(stderr, "kneecosim-orchestrator: {} ({}) is back: it takes its own place\n",
                     RoleName(r.role), DescribeProcess(r.before.host, r.before.pid));
          roster.TakeBack(r.before);
          last_accept = Clock::now();
        }
      }
      if (JoinMissing().empty()) break;
      const auto now = Clock::now();
      if (now >= deadline) {
        throw ProtocolError(fmt::format(
            "{}; no replacement was ready within {} s (--rejoin-timeout): {}; run {} stopped",
            replaced.front().loss, options.rejoin_timeout_s, JoinMissing(), options.run_id));
      }
      if (now >= keepalive) {
        // The survivors wait: the grant, resent, tells them the orchestrator is still there.
        lock.unlock();
        Grant(granted);
        lock.lock();
        keepalive = now + std::chrono::milliseconds(500);
      }
      const std::uint64_t seen = events;
      changed.wait_until(lock, std::min(deadline, keepalive),
                         [&] { return events != seen || stop_reason || abort_reason; });
    }
    lock.unlock();
    const RestartPoint point = checkpoint != nullptr ? checkpoint->point : RestartPoint{-1, -1, {}};
    PublishRollback(point, join_epoch);
    const double seconds = std::chrono::duration<double>(Clock::now() - detected).count();
    if (!extra.contains("restarts")) extra["restarts"] = nlohmann::ordered_json::array();
    for (const Replaced& r : replaced) {
      const JoinedParticipant& after = roster.joined().at(r.role);
      extra["restarts"].push_back({{"role", RoleName(r.role)},
                                   {"host_before", r.before.host},
                                   {"pid_before", r.before.pid},
                                   {"host_after", after.host},
                                   {"pid_after", after.pid},
                                   {"epoch", join_epoch},
                                   {"rolled_back_to_step", std::max<std::int64_t>(point.step, 0)},
                                   {"last_row_before", reached},
                                   {"steps_lost", reached - std::max<std::int64_t>(point.step, 0)},
                                   {"seconds_lost", seconds},
                                   {"detected_unix_s", detected_unix_s},
                                   {"rolled_back_unix_s", unix_now()}});
      fmt::print(stderr,
                 "kneecosim-orchestrator: {} replaced by {}: every participant rolled back to "
                 "step {} ({:.2f} s after the loss)\n",
                 RoleName(r.role), DescribeProcess(after.host, after.pid),
                 std::max<std::int64_t>(point.step, 0), seconds);
    }
    lock.lock();
  }

  // ---- OrchestratorEndpoint: what the orchestrator's loop (runtime/orchestrator_loop.h) needs.

  void Rollback(const RestartPoint& point) override { PublishRollback(point, epoch); }

  EndpointWake Await(std::vector<Waveform>& arrived, Clock::time_point wake_at,
                     std::int64_t row) override {
    std::unique_lock lock(mutex);
    ThrowIfStopped();
    wake_row = row;
    bool timed_out = false;
    if (events == seen_events) {
      timed_out = !changed.wait_until(lock, wake_at, [&] {
        return events != seen_events || stop_reason || abort_reason ||
               (!inbox.empty() && AllRecordedFrom(wake_row));
      });
    }
    ThrowIfStopped();
    // Events from now on wake the next wait: samples that come while the loop works on the ones
    // it takes now must not be slept through.
    seen_events = events;
    arrived.swap(inbox);
    std::deque<Announcement> pending;
    pending.swap(announces);
    lock.unlock();
    if (!pending.empty()) HandleAnnouncements(std::move(pending), RosterPhase::kStepping);
    return timed_out && arrived.empty() ? EndpointWake::kDeadline : EndpointWake::kChanged;
  }

  std::vector<Role> Lost(std::int64_t rows) override {
    std::lock_guard lock(mutex);
    complete_rows = std::max(complete_rows, rows);
    return LostParticipants();
  }

  void Replace(std::vector<Role> lost, const RecorderCheckpoint* checkpoint,
               std::int64_t granted) override {
    std::unique_lock lock(mutex);
    if (options.restarts <= 0) ThrowIfOver();
    Rejoin(lock, std::move(lost), checkpoint, granted, *extra);
  }

  std::string Waiting() const override { return ""; }

  void Finish() override {
    if (!refused.empty()) (*extra)["refused_participants"] = refused;
    // The last grant said every row is in; the participants' done only confirms they ended
    // their loop.
    std::unique_lock lock(mutex);
    changed.wait_until(lock, Clock::now() + kDoneTimeout, [&] { return done.size() == 3; });
    if (done.size() != 3) {
      std::vector<std::string> missing;
      for (const Role role : kAllRoles) {
        if (!done.contains(role)) missing.push_back(RoleName(role));
      }
      fmt::print(stderr,
                 "kneecosim-orchestrator: warning: every row recorded, but no done from {}\n",
                 fmt::join(missing, ", "));
    }
  }

  SteppingStats Step(const StepIo& io, nlohmann::ordered_json& run_extra) {
    extra = &run_extra;
    OrchestratorRules rules;
    rules.grant_lead = grant_lead;
    rules.pace = options.pace;
    rules.step_timeout_s = options.step_timeout_s;
    rules.run_name = "run " + options.run_id;
    return RunOrchestrator(scenario, *this, io, rules);
  }

  void Abort(const std::string& reason) {
    try {
      AbortMsg message;
      SetRunId(message.run_id(), options.run_id);
      message.step(-1);
      message.origin("orchestrator");
      message.reason(reason.substr(0, 1000));
      abort_writer.Write(message);
      // A participant whose announce is still unanswered has no run id yet and so ignores the
      // abort: refuse it with the reason, or it would wait out its join timeout.
      std::deque<Announcement> unanswered;
      {
        std::lock_guard lock(mutex);
        unanswered.swap(announces);
      }
      for (const Announcement& a : unanswered) {
        Acknowledge(a, false, fmt::format("run {} was aborted: {}", options.run_id, reason));
      }
      abort_writer.WaitForAcknowledgments(std::chrono::milliseconds(1000));
      if (!unanswered.empty()) ack_writer.WaitForAcknowledgments(std::chrono::milliseconds(1000));
    } catch (const std::exception&) {
      // Best effort: participants also notice the orchestrator's liveliness ending.
    }
  }

  const DdsOptions options;
  const Scenario scenario;
  const std::int64_t grant_lead;
  Roster roster{options.run_id, kProtocolVersion, BuildId(), options.restarts,
                kReplacementGrace};  // main thread only
  std::int64_t grants = 0;           // main thread only
  std::int32_t join_epoch = 0;       // main thread only: the epoch acknowledgements name
  nlohmann::ordered_json refused = nlohmann::ordered_json::array();  // main thread only
  RollbackMsg rollback_message;             // main thread only (reused: up to 180 kB)
  nlohmann::ordered_json* extra = nullptr;  // main thread only: run.json's fields of Step

  // Shared with the listener threads, guarded by `mutex`.
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::uint64_t events = 0;
  std::deque<Announcement> announces;
  std::set<std::pair<Role, std::string>> ready;
  std::set<Role> done;
  std::vector<Waveform> inbox;
  std::map<Role, std::int64_t> latest_step;
  std::int64_t wake_row = 0;
  std::uint64_t seen_events = 0;  ///< `events` when Await last took the inbox
  std::optional<std::string> abort_reason, stop_reason;
  std::int64_t foreign_samples = 0;
  std::map<Role, IgnoredSamples> participants_ignored;  // from the done messages
  std::int64_t unknown_writer_samples = 0;
  std::map<Role, WriterId> accepted_writers;  // the DDS participant of each joined process
  std::int64_t complete_rows = 0;             // trajectory rows recorded (steps 0..n-1)
  std::int32_t epoch = 0;                     // waveforms of other epochs are void
  Clock::time_point last_accept{}, last_announce_match{};  // for the roster's settle period

  // DDS entities: declared after the state their listeners touch, so they are destroyed first.
  Domain domain;
  Writer<RunConfigMsgPubSubType> config_writer;
  Writer<AnnounceAckMsgPubSubType> ack_writer;
  Writer<StepGrantMsgPubSubType> grant_writer;
  Writer<AbortMsgPubSubType> abort_writer;
  Writer<RollbackMsgPubSubType> rollback_writer;
  Reader<AnnounceMsgPubSubType> announce_reader;
  Reader<ReadyMsgPubSubType> ready_reader;
  Reader<StepDoneMsgPubSubType> done_reader;
  Reader<AbortMsgPubSubType> abort_reader;
  // The state topics: every participant's waveforms, the converged ones recorded.
  Reader<LegWaveformMsgPubSubType> left_reader;
  Reader<LegWaveformMsgPubSubType> right_reader;
  Reader<CrankWaveformMsgPubSubType> crank_reader;
};

DdsOrchestrator::DdsOrchestrator(const DdsOptions& options, const Scenario& scenario,
                                 std::int64_t grant_lead) {
  ValidateRunId(options.run_id);
  impl_ = std::make_unique<Impl>(options, scenario, grant_lead);
}

DdsOrchestrator::~DdsOrchestrator() = default;

std::vector<JoinedParticipant> DdsOrchestrator::Join(bool resume) {
  try {
    return impl_->Join(resume);
  } catch (const std::exception& error) {
    impl_->Abort(error.what());
    throw;
  }
}

SteppingStats DdsOrchestrator::Step(const StepIo& io, nlohmann::ordered_json& extra) {
  return impl_->Step(io, extra);
}

void DdsOrchestrator::Abort(const std::string& reason) { impl_->Abort(reason); }

void DdsOrchestrator::RequestStop(const std::string& reason) {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->stop_reason) impl_->stop_reason = reason;
  impl_->changed.notify_all();
}

std::vector<std::string> DdsOrchestrator::Addresses(const JoinedParticipant& participant) const {
  return impl_->domain.RemoteAddresses(participant.host, participant.pid);
}

std::vector<JoinedParticipant> DdsOrchestrator::Participants() const {
  std::vector<JoinedParticipant> participants;
  for (const auto& [role, participant] : impl_->roster.joined()) {
    participants.push_back(participant);
  }
  return participants;
}

OrchestratorCounters DdsOrchestrator::counters() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->foreign_samples, impl_->grants, impl_->unknown_writer_samples,
          impl_->participants_ignored};
}

}  // namespace kneecosim
